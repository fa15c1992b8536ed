import numpy as np
import pytest

from vqtam.som import make_lattice


def test_chain_positions_and_distances():
    lat = make_lattice(5, "chain")
    assert lat.shape == (5,)
    assert lat.positions[:, 0].tolist() == [0, 1, 2, 3, 4]
    assert lat.sq_distances[0, 4] == 16.0
    assert lat.are_neighbours(np.array([0, 0]), np.array([1, 2])).tolist() == [True, False]


def test_rect_lattice_neighbours():
    lat = make_lattice((3, 4), "rect")
    assert lat.n_neurons == 12
    # neuron (1, 1) = index 5 has 4 neighbours at distance 1
    assert int(np.sum(np.isclose(lat.sq_distances[5], 1.0))) == 4


def test_hex_lattice_has_six_unit_neighbours():
    lat = make_lattice((5, 5), "hex")
    inner = 2 * 5 + 2
    assert int(np.sum(lat.sq_distances[inner] == 1.0)) == 6
    assert np.allclose(lat.sq_distances, lat.sq_distances.T)


def test_lattice_is_read_only():
    lat = make_lattice(3)
    with pytest.raises(ValueError):
        lat.positions[0, 0] = 5.0


@pytest.mark.parametrize(
    ("shape", "topology", "match"),
    [
        (5, "ring", "topology must be one of 'chain', 'rect', 'hex'"),
        ((3, 4), "chain", "topology 'chain' needs a 1-D shape"),
        (0, "chain", "n_neurons must be an integer >= 1"),
        ((2, 2, 2), "rect", "lattice shape must have 1 or 2 entries"),
        (2.5, "chain", "n_neurons must be an integer"),
    ],
)
def test_bad_lattice(shape, topology, match):
    with pytest.raises((ValueError, TypeError), match=match):
        make_lattice(shape, topology)


@pytest.mark.parametrize("shape, topology", [(300, "chain"), ((6, 5), "rect"), ((6, 5), "hex")])
def test_a_lattice_pickles_as_its_recipe(shape, topology):
    import pickle

    lattice = make_lattice(shape, topology)
    blob = pickle.dumps(lattice)
    assert len(blob) < 1000  # not the (n, n) distances: 720 kB for the 300-neuron chain
    back = pickle.loads(blob)
    assert back.shape == lattice.shape and back.topology == topology
    assert np.array_equal(back.sq_distances, lattice.sq_distances)
    assert np.array_equal(back.positions, lattice.positions)
