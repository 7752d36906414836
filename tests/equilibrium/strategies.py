"""Hypothesis strategies for random stances."""

from __future__ import annotations

import math

import numpy as np
from hypothesis import strategies as st

from equilibrium import Contact, Stance


@st.composite
def stances(draw, min_contacts: int = 1, max_contacts: int = 6, max_tilt: float = 0.8,
            flat: bool = False, frictionless: bool = False) -> Stance:
    """A random stance: contacts in a 1 m box, normals tilted up to ``max_tilt`` rad."""
    n = draw(st.integers(min_contacts, max_contacts))
    seed = draw(st.integers(0, 2**32 - 1))
    rng = np.random.default_rng(seed)
    contacts = []
    for _ in range(n):
        pos = rng.uniform(-0.5, 0.5, 3)
        if flat:
            pos[2] = 0.0
            normal = np.array([0.0, 0.0, 1.0])
        else:
            tilt = rng.uniform(0.0, max_tilt)
            az = rng.uniform(0, 2 * math.pi)
            normal = np.array([math.sin(tilt) * math.cos(az), math.sin(tilt) * math.sin(az),
                               math.cos(tilt)])
        mu = 0.0 if frictionless else float(rng.uniform(0.2, 1.2))
        contacts.append(Contact.make(pos, normal, mu))
    mass = draw(st.floats(1.0, 1000.0))
    return Stance.make(contacts, mass)
