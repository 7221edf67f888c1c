"""The model's states and what each one is: a body's position or velocity (with the
body's mass), or a field state with the energy it stores.

The momentum and energy balance, the guesses, the reverse method and the CSV columns
iterate over these roles instead of naming states.  The bodies are the three of the
paper (eqs. 12-14), first in every model's state vector (:data:`INDEX`); a submodel
that adds a state (the compressible oil column, the oil's heating) declares it in its
own file with the role ``field`` (:mod:`shockopt.physics.submodels`), and each model
places the field states of its submodels after the bodies (``ShockModel.index``).
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class State:
    name: str
    label: str
    unit: str
    scale: float  # typical magnitude: the optimizer scales by it
    role: str = "field"  # 'position' or 'velocity' of a body, or 'field'
    body: str = ""  # the body a position or velocity belongs to


@dataclass(frozen=True)
class Body:
    """A rigid body of the shock train: its mass (a symbol of the parameter vector),
    its position and velocity states, and whether it moves at V0 at impact."""

    name: str
    mass: str
    position: str
    velocity: str
    moves_at_impact: bool

    def states(self) -> tuple[State, State]:
        return (
            State(self.position, f"{self.name} position", "m", 0.1, "position", self.name),
            State(self.velocity, f"{self.name} velocity", "m/s", 15.0, "velocity", self.name),
        )


#: cannon recoil parts (x1, v1), moving block with the pad (x2, v2), fixed block (x3, v3)
BODIES = (
    Body("cannon", "m_C", "x1", "v1", False),
    Body("moving block", "m_v", "x2", "v2", True),
    Body("fixed block", "m_f", "x3", "v3", True),
)
BODY_STATES = tuple(s for b in BODIES for s in b.states())

#: the bodies' states' places in every model's state vector (field states follow them)
INDEX = {s.name: i for i, s in enumerate(BODY_STATES)}
