"""Arms checked, not trusted (issue 16, item 4): implausible dynamic parameters are refused
before a run, in one line naming the link; the published arms pass."""

import copy

import numpy as np
import pytest

from vqtam.robot import DynamicArm
from vqtam.robot.plants.arm_check import LINK_BODY_RADIUS, check_dynamics, link_reach
from vqtam.robot.plants.arms import resolve_arm


def test_the_irb140_is_refused_naming_link_2():
    # the toolbox's IRB140 has link 2's centre of mass 198 km away: it used to run, with
    # holding torques of 2.6e7 N m
    with pytest.raises(ValueError, match=r"'IRB140' link 2: centre of mass 219 km") as e:
        DynamicArm("IRB140")
    assert "\n" not in str(e.value)


def test_the_stanford_arms_dynamics_are_refused():
    with pytest.raises(ValueError, match=r"'Stanford' link 2: centre of mass 1.05 m"):
        DynamicArm("Stanford")


@pytest.mark.parametrize("name", ["Puma560", "Panda", "UR3", "UR5", "UR10"])
def test_the_published_arms_pass(name):
    check_dynamics(resolve_arm(name), name)


def broken(mutate):
    arm = copy.deepcopy(resolve_arm("Puma560"))
    mutate(arm.links[2])
    return arm


@pytest.mark.parametrize(
    ("mutate", "match"),
    [
        (lambda link: setattr(link, "m", -1.0), "link 3: mass -1.0 kg"),
        (lambda link: setattr(link, "m", float("nan")), "link 3: mass nan kg"),
        (lambda link: setattr(link, "I", np.diag([-0.1, 0.1, 0.1])), "link 3: .* < 0"),
        (lambda link: setattr(link, "I", np.diag([0.01, 0.01, 0.1])), "triangle inequality"),
        (lambda link: setattr(link, "r", [0.0, 0.0, 5.0]), "link 3: centre of mass 5 m"),
        (lambda link: setattr(link, "r", [0.0, np.inf, 0.0]), "link 3: non-finite"),
    ],
)
def test_an_implausible_link_is_refused_in_one_line(mutate, match):
    with pytest.raises(ValueError, match=match) as e:
        check_dynamics(broken(mutate), "Puma560")
    assert "\n" not in str(e.value)


def test_a_massless_link_may_carry_a_rotor_only():
    check_dynamics(resolve_arm("Puma560"))  # link 1: m = 0, inertia about its axis only
    arm = copy.deepcopy(resolve_arm("Puma560"))
    arm.links[0].I = np.diag([0.1, 0.35, 0.0])
    with pytest.raises(ValueError, match="link 1: a massless link with inertia about more"):
        check_dynamics(arm)


def test_the_bound_is_the_links_reach():
    link = resolve_arm("Puma560").links[1]  # a = 0.4318 m
    assert link_reach(link) == pytest.approx(0.4318)
    arm = broken(lambda link: setattr(link, "r", [0.0, 0.0, 0.0]))
    reach = link_reach(arm.links[2]) + LINK_BODY_RADIUS
    arm.links[2].r = [0.0, 0.0, reach * 0.99]
    check_dynamics(arm)
    arm.links[2].r = [0.0, 0.0, reach * 1.01]
    with pytest.raises(ValueError, match="beyond the link's reach"):
        check_dynamics(arm)
