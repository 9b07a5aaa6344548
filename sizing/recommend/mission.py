"""A mission (rotorbase.sizing.mission.Mission) -> the Requirements builds are checked against.

Choices where the mission says nothing about real parts (stated in the CLI help):
- frame limits: propellers from ``FRAME_MIN_FRACTION`` x the mission's diameter up to
  its ``max_diameter`` (or the diameter itself when no maximum is given): a frame built
  for a diameter takes any smaller propeller down to that fraction;
- cells: exactly the mission's cell count (packs are combined in series to reach it);
- spraying segments are flown as ``SPRAY_POINTS`` equal sub-segments, each at the mass
  at its middle, so the charge is the midpoint-rule integral of current over time;
- forward-flight drag from the mission's airframe (rotorbase.sizing.forward) at the
  frame diameter; a recovery load factor is evaluated at the lightest possible
  take-off mass (payload + avionics closed with the fractions), exact when the fall
  has no drag (the default) since it then does not depend on mass.
"""

from __future__ import annotations

import math

from .evaluate import Requirements, Segment

FRAME_MIN_FRACTION = 0.75
SPRAY_POINTS = 4


def requirements_from_mission(mission, **overrides) -> Requirements:
    """Requirements of a mission, SI; ``overrides`` replace any Requirements field."""
    from rotorbase.sizing import atmosphere, forward

    rho = float(atmosphere.density(mission.altitude, mission.temperature_offset))
    a = float(atmosphere.speed_of_sound(mission.altitude, mission.temperature_offset))
    d_max = mission.max_diameter if math.isfinite(mission.max_diameter) else mission.diameter
    n = mission.rotor_count
    liquid = sum(s.sprayed_mass / s.liquid_density for s in mission.segments() if s.kind == "spray")
    dims = forward.resolve_airframe(mission.airframe, mission.diameter, n, liquid)
    area = float(forward.drag_area(dims, n)["total"])
    load_factor = mission.load_factor
    if mission.recovery:
        from rotorbase.sizing import loadfactor

        m_lb = (mission.payload_mass + mission.avionics_mass) / (1 - mission.structure_fraction - mission.wire_fraction)
        if math.isfinite(mission.fall_height):
            t_fall = loadfactor.fall_time_for_height(mission.fall_height, m_lb, mission.drag_area, rho)
        else:
            t_fall = mission.fall_time
        v1 = loadfactor.fall_velocity(t_fall, m_lb, mission.drag_area, rho)
        load_factor = float(loadfactor.recovery_load_factor(v1, mission.response_time, m_lb, mission.drag_area, rho, include_drag=mission.include_drag))

    segs = []
    dropped = 0.0
    for s in mission.segments():
        drag = float(forward.parasitic_drag(s.speed, area, rho)) if s.speed > 0 else 0.0
        if s.kind == "full_throttle":
            segs.append(Segment(s.duration, mass_drop=dropped, full_throttle=True, label="full throttle"))
        elif s.kind == "spray":
            total = s.sprayed_mass
            for k in range(SPRAY_POINTS):
                mid = dropped + total * (k + 0.5) / SPRAY_POINTS
                segs.append(Segment(s.duration / SPRAY_POINTS, mass_drop=mid, drag=drag, speed=s.speed, label="spray"))
            dropped += total
        else:
            segs.append(Segment(s.duration, mass_drop=dropped, drag=drag, speed=s.speed, climb_rate=s.climb_rate, label=s.kind))
    hover_time = sum(s.duration for s in mission.segments())
    base = dict(
        rotor_count=n,
        payload_mass=mission.payload_mass,
        avionics_mass=mission.avionics_mass,
        payload_power=mission.payload_power,
        avionics_power=mission.avionics_power,
        flight_time=hover_time,
        segments=tuple(segs),
        load_factor=load_factor,
        min_cells=int(mission.cells),
        max_cells=int(mission.cells),
        structure_fraction=mission.structure_fraction,
        wire_fraction=mission.wire_fraction,
        usable_fraction=mission.usable_fraction,
        density=rho,
        speed_of_sound=a,
        max_tip_mach=mission.tip_mach_limit,
        min_diameter=FRAME_MIN_FRACTION * mission.diameter,
        max_diameter=d_max,
        hover_throttle_limit=mission.hover_throttle_limit,
        cell_max_voltage=mission.cell_full_voltage,
    )
    base.update(overrides)
    return Requirements(**base)

