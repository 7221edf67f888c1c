"""The one parameter table: every model value, its symbol, units and whether it can be freed.

Each :class:`Parameter` row says where the value lives in a problem file
(``model.<key>``), its symbol in the equations and its slot in the parameter
vector ``p`` (rows with a symbol, in table order), its SI unit (the problem
file's numbers and pint's target), how a report shows it, and whether the
optimizer may free it (``design.free``).  The schema, the transcriptions, the
attainability checks, the report and the summary.json keys all read this table.

Adding a model value is one row here plus a field of ``ModelSpec``
(:mod:`shockopt.config.schema`, which a test keeps in step with this table).
Freeing the moving mass keeps the shock mass m_v + m_f fixed
(:func:`apply_free`): the one coupled rule.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Parameter:
    key: str  # problem-file key under model:
    symbol: str | None  # name in the equations and the vector p; None: not in p
    label: str  # for reports
    si: str  # SI unit, as pint reads it
    display: str  # report unit
    factor: float  # SI value * factor = value in the display unit
    freeable: bool = False
    figures: bool = False  # read by the adequacy figures of every run (the oil's heat)
    #: the 95 % half-width, relative, of what a test hall knows of the value before its
    #: shots, where the problem declares no spread (the calibration's prior)
    prior: float | None = None

    def used_by(self, shock) -> bool:
        """Whether a model of these submodels (a ShockModel) reads this value: a value
        of the paper's, of the adequacy figures, or of one of its active submodels
        (:attr:`Submodel.keys <shockopt.physics.submodel.Submodel.keys>`)."""
        from shockopt.physics.submodels import registered

        owners = [s.name for s in registered() if self.key in s.keys]
        return self.figures or not owners or any(n in shock.names for n in owners)


PARAMETERS = (
    Parameter("impact_velocity", "V0", "impact velocity V0", "m/s", "m/s", 1.0, True, prior=0.02),
    Parameter("recoil_mass", "m_C", "recoil mass m_C", "kg", "kg", 1.0),
    Parameter("moving_mass", "m_v", "moving block m_v", "kg", "kg", 1.0, True),
    Parameter("fixed_mass", "m_f", "fixed block m_f", "kg", "kg", 1.0),
    Parameter("pad_stiffness", "k_p", "pad stiffness k_p", "N/m", "MN/m", 1e-6, True, prior=0.3),
    Parameter("pad_damping", "c_p", "pad damping c_p", "N*s/m", "kN s/m", 1e-3, True, prior=0.5),
    Parameter("consistency", "K", "consistency K (eta)", "Pa*s^n", "Pa s^n", 1.0, prior=0.3),
    Parameter("flow_index", "n", "flow index n", "", "-", 1.0, prior=0.1),
    Parameter("land_length", "L", "land length L", "m", "mm", 1e3, True),
    Parameter("cylinder_radius", "R_c", "cylinder radius R_c", "m", "mm", 1e3),
    Parameter("rod_radius", "r_rod", "rod radius r_rod", "m", "mm", 1e3),
    Parameter("gap_radius", "R_p", "orifice bore radius R_p", "m", "mm", 1e3),
    Parameter("recuperator_force", "F_rec", "recuperator force, eq. (5)", "N", "N", 1.0),
    Parameter("recuperator_length", "l_rec", "recuperator length, eq. (5)", "m", "m", 1.0),
    Parameter("recuperator_exponent", "g_rec", "recuperator exponent, eq. (5)", "", "-", 1.0),
    Parameter("brake_coefficient", "c_brk", "recoil brake, eq. (8)", "N*s/m", "N s/m", 1.0),
    Parameter("friction", "F_fr", "friction, eq. (9)", "N", "N", 1.0),
    Parameter("recoil_length", None, "admissible recoil travel", "m", "mm", 1e3),
    Parameter("speed_smoothing", "v_eps", "smoothing speed of V^n", "m/s", "m/s", 1.0),
    # beyond the paper (docs/model.md): the gap jet's kinetic loss, the compressible
    # column (no bulk modulus: incompressible, the paper), the heating; which submodel
    # reads each: its Submodel.keys
    Parameter("kinetic_loss", "zeta", "kinetic loss coefficient zeta", "", "-", 1.0, prior=0.5),
    Parameter("bulk_modulus", "beta0", "bulk modulus beta0", "Pa", "GPa", 1e-9, True, prior=0.3),
    Parameter("bulk_modulus_slope", "k_beta", "modulus slope k", "", "-", 1.0),
    # freeable (a new simulator's chamber insert): the column's compliance only slows the
    # rise, so a design shortens it until the stroke the event uses, plus
    # design.column_margin, fills it (formulation.stroke_limit_of)
    Parameter("oil_column", "l_oil", "oil column at stroke 0", "m", "mm", 1e3, True),
    Parameter("oil_density", "rho0", "oil density rho0", "kg/m^3", "kg/m^3", 1.0, figures=True),
    Parameter(
        "oil_specific_heat",
        "c_oil",
        "oil specific heat c_p",
        "J/(kg*K)",
        "kJ/(kg K)",
        1e-3,
        figures=True,
    ),
)

BY_KEY = {p.key: p for p in PARAMETERS}


def _derived_symbols() -> tuple[str, ...]:
    from shockopt.physics.submodels import registered

    return tuple(sym for s in registered() for sym in s.derived_symbols)


#: the parameter vector p: the rows' symbols in order, then the values the submodels
#: derive from the machine (Submodel.derived: the heating's start temperature and the
#: oil's Walther coefficients), SI
PARAM_NAMES = tuple(p.symbol for p in PARAMETERS if p.symbol is not None) + _derived_symbols()
NP = len(PARAM_NAMES)
#: the values the optimizer may free (``design.free``), with their SI units
FREEABLE = {p.key: p.si for p in PARAMETERS if p.freeable}


def apply_free(values: dict, shock_mass: float) -> dict:
    """Model-key changes (SI) for values of free parameters: freeing the moving mass
    keeps the shock mass m_v + m_f fixed, every other value is set as it is.  Works
    on numbers and on CasADi expressions alike."""
    changes = dict(values)
    if "moving_mass" in values:
        changes["fixed_mass"] = shock_mass - values["moving_mass"]
    return changes


def free_key(key: str) -> str:
    """summary.json key of a free parameter: its name and SI unit, e.g. pad_stiffness_N_m."""
    return f"{key}_{FREEABLE[key].replace('*', '_').replace('/', '_')}"


def display(key: str, value: float) -> str:
    """The value in its report unit, e.g. '510 MN/m'."""
    p = BY_KEY[key]
    unit = "" if p.display == "-" else f" {p.display}"
    return f"{value * p.factor:.6g}{unit}"
