"""The stance model (paper, eqs. 1–6) and its validation."""

from __future__ import annotations

import math

import numpy as np
import pytest

from equilibrium import (
    Contact,
    InvalidContact,
    InvalidStance,
    Stance,
    StanceFileError,
)


def test_contact_normal_is_normalised_on_input():
    c = Contact.make((0, 0, 0), (0, 0, 3), 0.5)
    assert c.normal == (0.0, 0.0, 1.0)


@pytest.mark.parametrize("normal", [(0, 0, 0), (0.0, 0.0, 0.0)])
def test_contact_rejects_a_zero_normal(normal):
    with pytest.raises(InvalidContact, match="non-zero"):
        Contact.make((0, 0, 0), normal, 0.5)


@pytest.mark.parametrize("field,kwargs", [
    ("position", {"position": (math.nan, 0, 0)}),
    ("position", {"position": (math.inf, 0, 0)}),
    ("normal", {"normal": (0, math.nan, 1)}),
    ("friction", {"friction": -0.1}),
    ("friction", {"friction": math.nan}),
    ("max_normal_force", {"max_normal_force": -1.0}),
    ("position", {"position": (0, 0)}),
    ("friction", {"friction": True}),
])
def test_contact_rejects_bad_values_naming_the_field(field, kwargs):
    args = {"position": (0, 0, 0), "normal": (0, 0, 1), "friction": 0.5} | kwargs
    with pytest.raises(InvalidContact) as info:
        Contact.make(**args)
    assert info.value.field == field


def test_tangent_basis_is_orthonormal_and_right_handed():
    c = Contact.make((0, 0, 0), (0.3, -0.4, 0.8), 0.5)
    t1, t2 = c.tangent_basis()
    frame = np.column_stack([t1, t2, c.nu])
    assert np.allclose(frame.T @ frame, np.eye(3), atol=1e-12)
    assert np.isclose(np.linalg.det(frame), 1.0)


def test_stance_rejects_no_contacts_bad_mass_and_tilted_gravity():
    c = Contact.make((0, 0, 0), (0, 0, 1), 0.5)
    with pytest.raises(InvalidStance):
        Stance.make([], 1.0)
    for mass in (0.0, -1.0, math.nan, math.inf):
        with pytest.raises(InvalidStance):
            Stance.make([c], mass)
    with pytest.raises(InvalidStance, match="-z"):
        Stance.make([c], 1.0, (1.0, 0.0, -9.81))
    with pytest.raises(InvalidStance):
        Stance.make([c], 1.0, (0.0, 0.0, 9.81))


def test_socp_data_has_the_shapes_and_blocks_of_eq_6():
    contacts = [Contact.make((1, 2, 3), (0, 0, 1), 0.5), Contact.make((-1, 0, 0), (1, 0, 1), 0.7)]
    s = Stance.make(contacts, 2.0)
    d = s.socp_data()
    assert d.A1.shape == (6, 6) and d.A2.shape == (6, 2) and d.t.shape == (6,)
    assert d.B.shape == (6, 6) and d.u.shape == (6,)
    assert np.allclose(d.A1[:3, :3], np.eye(3))
    assert np.allclose(d.A1[3:, :3] @ np.array([1.0, 0, 0]), np.cross([1, 2, 3], [1, 0, 0]))
    assert np.allclose(d.t[:3], [0, 0, 2.0 * 9.81])
    nu = np.array([1, 0, 1]) / math.sqrt(2)
    assert np.allclose(d.B[3:, 3:], np.eye(3) - np.outer(nu, nu))
    assert np.allclose(d.u[3:], 0.7 * nu)


def test_symmetric_quadruped_with_vertical_forces_satisfies_eq_6_at_its_centre():
    pos = [(0.3, 0.2, 0), (0.3, -0.2, 0), (-0.3, 0.2, 0), (-0.3, -0.2, 0)]
    s = Stance.make([Contact.make(p, (0, 0, 1), 0.6) for p in pos], 10.0)
    d = s.socp_data()
    x = np.tile([0, 0, 10.0 * 9.81 / 4], 4)
    assert d.residual(x, [0.0, 0.0]) < 1e-9
    assert d.cone_violation(x) <= 0.0
    assert d.residual(x, [0.1, 0.0]) > 1.0  # moment balance fails elsewhere


def test_stance_from_dict_names_a_missing_or_unknown_field():
    good = {"mass": 1.0, "contacts": [{"position": [0, 0, 0], "normal": [0, 0, 1],
                                       "friction": 0.5}]}
    assert Stance.from_dict(good).n_contacts == 1
    with pytest.raises(StanceFileError, match="missing field 'mass'"):
        Stance.from_dict({"contacts": good["contacts"]})
    with pytest.raises(StanceFileError, match="missing field 'friction'"):
        Stance.from_dict({"mass": 1.0, "contacts": [{"position": [0, 0, 0],
                                                     "normal": [0, 0, 1]}]})
    with pytest.raises(StanceFileError, match="unknown field 'max_normal_forc'"):
        Stance.from_dict({"mass": 1.0, "contacts": [dict(good["contacts"][0],
                                                         max_normal_forc=3.0)]})
    with pytest.raises(StanceFileError, match="empty"):
        Stance.from_dict({"mass": 1.0, "contacts": []})


def test_stance_round_trips_through_its_file(tmp_path):
    s = Stance.make([Contact.make((0.1, 0.2, 0.3), (0, 1, 1), 0.4, 50.0)], 3.0)
    path = tmp_path / "s.json"
    s.save(path)
    assert Stance.load(path) == s
    assert Stance.load(path).fingerprint() == s.fingerprint()


def test_stance_file_with_nan_literal_is_rejected(tmp_path):
    path = tmp_path / "s.json"
    path.write_text('{"mass": NaN, "contacts": []}')
    with pytest.raises(StanceFileError, match="non-finite"):
        Stance.load(path)


def test_length_scale_and_weight():
    s = Stance.make([Contact.make((1, 0, 0), (0, 0, 1), 0.5),
                     Contact.make((-1, 0, 0), (0, 0, 1), 0.5)], 2.0)
    assert s.length_scale == pytest.approx(1.0)
    assert s.weight == pytest.approx(2.0 * 9.81)
    assert Stance.make([Contact.make((5, 5, 5), (0, 0, 1), 0.5)], 1.0).length_scale == 1.0
