"""Segment masses, centres of mass and moments of inertia of a subject, from published tables.

Two tables, each row carried over with its source:

* ``"winter"``: Winter, D. A. (2009), *Biomechanics and Motor Control of Human Movement*, 4th
  ed., Wiley, Table 4.1 (Dempster's cadaver data as adapted by Winter): mass as a fraction of
  body mass; centre of mass as a fraction of the segment length from the proximal landmark;
  radius of gyration about the centre of mass as a fraction of the segment length. Segment
  lengths as fractions of stature H (Winter, after Drillis and Contini): thigh 0.245 H, leg
  0.246 H, upper arm 0.186 H, forearm 0.146 H, hand 0.108 H.
* ``"de_leva"``: de Leva, P. (1996), Adjustments to Zatsiorsky-Seluyanov's segment inertia
  parameters, *J. Biomech.* 29(9):1223-1230, Table 4, male and female: mass in % of body mass,
  centre of mass in % of the segment length from the first landmark, radius of gyration in %
  of the length about the transverse axis (the one sagittal-plane rotation turns about).
  Segment lengths from stature: de Leva's male reference lengths for a 1.741 m stature
  (thigh 0.2425 H, shank 0.2493 H, foot 0.1482 H, trunk 0.3055 H); other segments, and every
  female segment, need the measured length (``length=``).

``segment(name, body_mass, height)`` returns a :class:`Segment`; ``Segment.link()`` the
:class:`jointload.Link` in jointload's frame (origin at the proximal joint, x toward the distal
one, centre of mass on the x axis). A row whose proximal end is not a joint centre (de Leva's
foot, heel to toe; the head, from the vertex) gives a Segment but no Link: place it yourself.

Example::

    import jointload as jl

    shank = jl.anthropometry.segment("leg", body_mass=75.0, height=1.75)          # Winter
    thigh = jl.anthropometry.segment("thigh", 75.0, 1.75, table="de_leva", sex="male")
    links = [thigh.link(joint="hip"), shank.link("shank", joint="knee")]
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal, cast

import jointload as jl

__all__ = ["Row", "Segment", "TABLES", "rows", "segment"]


@dataclass(frozen=True)
class Row:
    """One row of a table: fractions as the source gives them (converted from % for de Leva).

    ``joint_end``: which landmark is the joint the segment turns about in jointload's frame
    ("first", "last"), or None when neither is a joint centre.
    """

    segment: str
    landmarks: str
    mass: float
    com: float  # from the first landmark, fraction of the length
    gyration: float | None  # about the centre of mass, fraction of the length
    joint_end: Literal["first", "last"] | None
    length_per_height: float | None
    source: str


_WINTER = "Winter (2009), Table 4.1"
_WINTER_H = "Winter (2009), after Drillis and Contini"


def _winter(
    segment: str, landmarks: str, mass: float, com: float, gyration: float | None, length_per_height: float | None
) -> Row:
    source = _WINTER + (f"; length {length_per_height} H, {_WINTER_H}" if length_per_height else "")
    return Row(segment, landmarks, mass, com, gyration, "first", length_per_height, source)


# Winter (2009), Table 4.1: mass fraction, COM from the proximal end, Rg about the COM.
WINTER: dict[str, Row] = {
    r.segment: r
    for r in [
        _winter("hand", "wrist axis -> knuckle II middle finger", 0.006, 0.506, 0.297, 0.108),
        _winter("forearm", "elbow axis -> ulnar styloid", 0.016, 0.430, 0.303, 0.146),
        _winter("upper arm", "glenohumeral axis -> elbow axis", 0.028, 0.436, 0.322, 0.186),
        _winter("forearm + hand", "elbow axis -> ulnar styloid", 0.022, 0.682, 0.468, 0.146),
        _winter("foot", "lateral malleolus -> head of metatarsal II", 0.0145, 0.50, 0.475, None),
        _winter("leg", "femoral condyles -> medial malleolus", 0.0465, 0.433, 0.302, 0.246),
        _winter("thigh", "greater trochanter -> femoral condyles", 0.100, 0.433, 0.323, 0.245),
        _winter("foot + leg", "femoral condyles -> medial malleolus", 0.061, 0.606, 0.416, 0.246),
        # Thigh + leg: greater trochanter to medial malleolus, 0.245 H + 0.246 H.
        _winter("total leg", "greater trochanter -> medial malleolus", 0.161, 0.447, 0.326, 0.491),
        _winter("head + neck", "C7-T1 -> ear canal", 0.081, 1.000, 0.495, None),
        _winter("HAT", "greater trochanter -> glenohumeral joint", 0.678, 0.626, 0.496, None),
        _winter("trunk + head + neck", "greater trochanter -> glenohumeral joint", 0.578, 0.66, 0.503, None),
        _winter("thorax", "C7-T1 -> T12-L1", 0.216, 0.82, None, None),
        _winter("abdomen", "T12-L1 -> L4-L5", 0.139, 0.44, None, None),
        _winter("pelvis", "L4-L5 -> greater trochanter", 0.142, 0.105, None, None),
    ]
}

_DE_LEVA = "de Leva (1996), Table 4"
_DE_LEVA_H = "de Leva (1996), male reference stature 1.741 m"

# de Leva (1996), Table 4: (landmarks, joint end, mass %, COM %, r_trans %) female, male;
# male segment lengths as fractions of stature.
_DE_LEVA_ROWS = [
    ("head", "vertex -> mid-gonion", None, (6.68, 58.94, 35.9), (6.94, 59.76, 37.6), None),
    ("trunk", "suprasternale -> mid-hip", "last", (42.57, 41.51, 33.9), (43.46, 44.86, 34.7), 0.3055),
    ("upper trunk", "suprasternale -> xiphion", None, (15.45, 20.77, 50.2), (15.96, 29.99, 45.4), None),
    ("middle trunk", "xiphion -> omphalion", None, (14.65, 45.12, 35.4), (16.33, 45.02, 38.3), None),
    ("lower trunk", "omphalion -> mid-hip", "last", (12.47, 49.20, 40.2), (11.17, 61.15, 55.1), None),
    ("upper arm", "shoulder -> elbow joint centre", "first", (2.55, 57.54, 26.0), (2.71, 57.72, 26.9), None),
    ("forearm", "elbow -> wrist joint centre", "first", (1.38, 45.59, 25.7), (1.62, 45.74, 26.5), None),
    ("hand", "wrist joint centre -> 3rd metacarpale", "first", (0.56, 74.74, 45.4), (0.61, 79.00, 51.3), None),
    ("thigh", "hip -> knee joint centre", "first", (14.78, 36.12, 36.4), (14.16, 40.95, 32.9), 0.2425),
    ("shank", "knee joint centre -> lateral malleolus", "first", (4.81, 44.16, 26.7), (4.33, 44.59, 24.9), 0.2493),
    ("foot", "heel -> toe tip", None, (1.29, 40.14, 27.9), (1.37, 44.15, 24.5), 0.1482),
]


def _de_leva(sex: str) -> dict[str, Row]:
    out = {}
    for name, landmarks, end, female, male in ((r[0], r[1], r[2], r[3], r[4]) for r in _DE_LEVA_ROWS):
        mass, com, gyration = female if sex == "female" else male
        per_h = next(r[5] for r in _DE_LEVA_ROWS if r[0] == name) if sex == "male" else None
        source = f"{_DE_LEVA}, {sex}" + (f"; length {per_h} H, {_DE_LEVA_H}" if per_h else "")
        joint_end = cast("Literal['first', 'last'] | None", end)
        out[name] = Row(name, landmarks, mass / 100.0, com / 100.0, gyration / 100.0, joint_end, per_h, source)
    return out


TABLES: dict[tuple[str, str], dict[str, Row]] = {
    ("winter", "male"): WINTER,
    ("winter", "female"): WINTER,  # Dempster's cadavers: one table for both
    ("de_leva", "male"): _de_leva("male"),
    ("de_leva", "female"): _de_leva("female"),
}


def rows(table: str = "winter", sex: str = "male") -> dict[str, Row]:
    """The rows of a table by segment name (``table`` "winter" or "de_leva"; ``sex`` "male"
    or "female")."""
    try:
        return TABLES[(table, sex)]
    except KeyError:
        raise ValueError(
            f"anthropometry: expected table 'winter' or 'de_leva' and sex 'male' or 'female', found {table!r}, {sex!r}"
        ) from None


@dataclass(frozen=True)
class Segment:
    """A subject's segment: mass (kg), length (m), centre of mass and radius of gyration (m,
    the centre of mass from the row's first landmark), the moment of inertia about the centre
    of mass (kg m^2), and where the numbers come from."""

    name: str
    mass: float
    length: float
    com_from_first: float
    radius_of_gyration: float | None
    joint_end: Literal["first", "last"] | None
    source: str

    @property
    def inertia(self) -> float | None:
        """m k^2 about the centre of mass, kg m^2 (None where the table has no radius)."""
        k = self.radius_of_gyration
        return None if k is None else self.mass * k * k

    @property
    def com_from_joint(self) -> float:
        """The centre of mass's distance from the joint end, m."""
        if self.joint_end is None:
            raise ValueError(f"{self.name}: neither end of the segment is a joint centre ({self.source})")
        return self.com_from_first if self.joint_end == "first" else self.length - self.com_from_first

    def link(self, name: str | None = None, joint: str | None = None) -> jl.Link:
        """The segment as a jointload Link: origin at its joint end, centre of mass on the x
        axis. Raises ValueError when neither end is a joint centre or the table gives no radius
        of gyration."""
        inertia = self.inertia
        if inertia is None:
            raise ValueError(f"{self.name}: the table gives no radius of gyration ({self.source})")
        return jl.Link(name or self.name.replace(" ", "_"), self.length, self.mass, (self.com_from_joint, 0.0),
                       inertia, joint=joint)


def segment(
    name: str,
    body_mass: float,
    height: float | None = None,
    *,
    length: float | None = None,
    table: str = "winter",
    sex: str = "male",
) -> Segment:
    """A segment of a subject of ``body_mass`` (kg): its length measured (``length=``, m) or
    from ``height`` (m) by the table's stature fraction; see the module docstring."""
    table_rows = rows(table, sex)
    if name not in table_rows:
        raise ValueError(f"anthropometry: expected a segment of {table!r} in {sorted(table_rows)}, found {name!r}")
    row = table_rows[name]
    if not (body_mass > 0.0):
        raise ValueError(f"body_mass: expected a mass > 0 kg, found {body_mass!r}")
    if length is None:
        if height is None or row.length_per_height is None:
            raise ValueError(
                f"{name}: expected length= (m), as {row.source} gives no length of this segment from stature"
                if row.length_per_height is None
                else f"{name}: expected height= or length=, found neither"
            )
        if not (height > 0.0):
            raise ValueError(f"height: expected a stature > 0 m, found {height!r}")
        length = row.length_per_height * height
    elif not (length > 0.0):
        raise ValueError(f"length: expected a length > 0 m, found {length!r}")
    return Segment(
        name=name,
        mass=row.mass * body_mass,
        length=length,
        com_from_first=row.com * length,
        radius_of_gyration=None if row.gyration is None else row.gyration * length,
        joint_end=row.joint_end,
        source=row.source,
    )
