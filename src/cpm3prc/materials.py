"""Catalogue of flexure materials: E, nu, rho and sigma_y, each with its source.

Values are stored in SI (Pa, kg/m^3) and were typed from the sources named in each
entry, in the units those sources print (converted here: 1 ksi = 6.894757 MPa,
1 Msi = 6.894757 GPa, 1 lb/in^3 = 27.679905 g/cm^3).  Where a source gives a range or
a minimum, the entry says which number was taken: a design check should use a
guaranteed minimum yield strength, not a typical one.

The Ti-6Al-4V and Al 7075-T6 entries are the values of the paper's Tables 1 and 2
(Li & Xu 2009), which are the ASM / MatWeb data-sheet values for those alloys.

Use :func:`get` (or :meth:`cpm3prc.CPMParameters.with_material`) with a name; names
are matched without case, spaces, hyphens or underscores, so ``"Ti-6Al-4V"``,
``"ti6al4v"`` and ``"TI_6AL_4V"`` are the same entry.

Examples
--------
>>> from cpm3prc import materials
>>> m = materials.get("Al 7075-T6")
>>> round(m.E / 1e9, 1), m.nu, round(m.rho), round(m.sigma_y / 1e6)
(71.7, 0.33, 2810, 503)
"""

from __future__ import annotations

from dataclasses import dataclass

from . import _catalogue

__all__ = ["Material", "MATERIALS", "get", "names"]


@dataclass(frozen=True)
class Material:
    """One flexure material, SI units.

    Attributes
    ----------
    key : str
        Catalogue name (lower case), e.g. ``"ti6al4v"``.
    name : str
        Designation and temper, e.g. ``"Ti-6Al-4V (Grade 5), annealed"``.
    E : float
        Young's modulus [Pa].
    nu : float
        Poisson's ratio [-].
    rho : float
        Density [kg/m^3].
    sigma_y : float
        0.2 % offset yield strength [Pa] (typical or minimum: see ``basis``).
    source : str
        Where the values come from (data sheet or handbook) and the values as printed there.
    basis : str
        Which number of the source was taken for ``sigma_y`` (typical, minimum, ...).
    """

    key: str
    name: str
    E: float
    nu: float
    rho: float
    sigma_y: float
    source: str
    basis: str

    def as_fields(self) -> dict[str, float]:
        """The four :class:`~cpm3prc.CPMParameters` fields ``E, nu, rho, sigma_y`` (SI)."""
        return {"E": self.E, "nu": self.nu, "rho": self.rho, "sigma_y": self.sigma_y}


_KSI = 6.894757e6  # Pa
_MSI = 6.894757e9  # Pa
_LB_IN3 = 27679.905  # kg/m^3


def _m(key: str, name: str, *, E: float, nu: float, rho: float, sigma_y: float,
       source: str, basis: str) -> Material:
    return Material(key, name, E, nu, rho, sigma_y, source, basis)


_ENTRIES = [
    _m("al7075_t6", "Aluminium 7075-T6 / 7075-T651",
       E=71.7e9, nu=0.33, rho=2810.0, sigma_y=503e6,
       source="ASM Aerospace Specification Metals / MatWeb data sheet 'Aluminum 7075-T6; "
              "7075-T651': E = 71.7 GPa, Poisson's ratio 0.33, density 2.81 g/cc, tensile "
              "yield strength 503 MPa; the paper's Table 2 uses the same four values",
       basis="typical yield strength (MMPDS A-basis minimum for 7075-T6 sheet is lower)"),
    _m("al6061_t6", "Aluminium 6061-T6 / 6061-T651",
       E=68.9e9, nu=0.33, rho=2700.0, sigma_y=276e6,
       source="ASM Aerospace Specification Metals / MatWeb data sheet 'Aluminum 6061-T6; "
              "6061-T651': E = 68.9 GPa, Poisson's ratio 0.33, density 2.70 g/cc, tensile "
              "yield strength 276 MPa",
       basis="typical yield strength"),
    _m("ti6al4v", "Ti-6Al-4V (Grade 5), annealed",
       E=113.8e9, nu=0.342, rho=4430.0, sigma_y=880e6,
       source="ASM Aerospace Specification Metals / MatWeb data sheet 'Titanium Ti-6Al-4V "
              "(Grade 5), Annealed': E = 113.8 GPa, Poisson's ratio 0.342, density "
              "4.43 g/cc, tensile yield strength 880 MPa; the paper's Table 1 uses the same "
              "four values",
       basis="typical yield strength"),
    _m("spring_steel", "Spring steel 50CrV4 (1.8159, SAE 6150), quenched and tempered",
       E=210e9, nu=0.30, rho=7850.0, sigma_y=1200e6,
       source="yield: EN 10089:2002 (hot-rolled steels for quenched and tempered springs), "
              "50CrV4 +QT, R_p0.2 >= 1200 MPa; E = 210 GPa and nu = 0.3: EN 1993-1-1 "
              "cl. 3.2.6 (design values for steel); density 7850 kg/m^3: EN 1991-1-1 Table A.4",
       basis="specified minimum 0.2 % proof strength after quenching and tempering"),
    _m("ss17_4ph_h900", "17-4 PH stainless steel (UNS S17400, AISI 630), condition H900",
       E=28.5 * _MSI, nu=0.272, rho=0.282 * _LB_IN3, sigma_y=170 * _KSI,
       source="AK Steel 17-4 PH Stainless Steel Product Data Bulletin: modulus of elasticity "
              "28.5 x 10^6 psi (196.5 GPa), density 0.282 lb/in^3 (7.81 g/cm^3), H900 0.2 % "
              "yield strength 170 ksi (1172 MPa) minimum (ASTM A564); Poisson's ratio 0.272: "
              "MatWeb '17-4PH Stainless Steel, H900'",
       basis="specified minimum yield strength, condition H900 (typical is about 185 ksi)"),
    _m("becu_c17200", "Beryllium copper C17200 (Alloy 25), temper TF00 (AT, age hardened)",
       E=19.0 * _MSI, nu=0.30, rho=0.302 * _LB_IN3, sigma_y=140 * _KSI,
       source="Little Falls Alloys / Materion C17200 (Alloy 25) data: modulus of elasticity "
              "19 x 10^6 psi (131 GPa), density 0.302 lb/in^3 (8.36 g/cm^3), Poisson's "
              "ratio 0.30; yield strength of TF00 strip 140 ksi to 175 ksi (965-1205 MPa), "
              "ASTM B194",
       basis="lower end of the TF00 yield-strength range (140 ksi)"),
]

#: The catalogue, keyed by :attr:`Material.key`.
MATERIALS: dict[str, Material] = {m.key: m for m in _ENTRIES}

#: Other spellings accepted by :func:`get` (normalised: lower case, no ``-_ ``/``.``).
_ALIASES = {
    "7075": "al7075_t6", "al7075": "al7075_t6", "aluminium7075t6": "al7075_t6",
    "aluminum7075t6": "al7075_t6",
    "6061": "al6061_t6", "al6061": "al6061_t6", "aluminium6061t6": "al6061_t6",
    "aluminum6061t6": "al6061_t6",
    "ti64": "ti6al4v", "titanium": "ti6al4v", "grade5": "ti6al4v",
    "50crv4": "spring_steel", "springsteel50crv4": "spring_steel",
    "174ph": "ss17_4ph_h900", "174phh900": "ss17_4ph_h900", "aisi630": "ss17_4ph_h900",
    "s17400": "ss17_4ph_h900",
    "becu": "becu_c17200", "c17200": "becu_c17200", "berylliumcopper": "becu_c17200",
    "cube": "becu_c17200",
}


_LOOKUP = _catalogue.index(MATERIALS, _ALIASES)


def names() -> list[str]:
    """The catalogue names, as accepted by :func:`get`."""
    return list(MATERIALS)


def get(name: str) -> Material:
    """The catalogue entry called ``name`` (case, spaces, ``-``, ``_`` ignored).

    Raises
    ------
    ParameterError
        For a name not in the catalogue; the message lists the catalogue.
    """
    return _catalogue.get("material", name, MATERIALS, _LOOKUP)
