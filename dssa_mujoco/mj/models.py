"""The bundled MJCF files (``models/*.xml``) and what every vehicle's model
builder does to a spec: set a tendon, make a damper a plain force actuator,
strip a model to its mechanics.  The vehicles' own builders are in
``vehicles/`` (``quarter_car.build``, ``full_car_model.build``)."""

from __future__ import annotations

import mujoco

from ..resources import model_path


def set_tendon(spec, name, k, c, preload_N):
    """Set tendon ``name`` of ``spec``: stiffness ``k``, damping ``c``, and
    the spring length that makes its force ``preload_N`` at zero length."""
    t = spec.tendon(name)
    t.stiffness[0] = k
    t.damping[0] = c
    # Tendon spring force -k (L - L0) equals the preload at L = 0.
    length = preload_N / k
    t.springlength[:] = (length, length)


def load_spec(name: str) -> mujoco.MjSpec:
    return mujoco.MjSpec.from_file(str(model_path(name)))


def plain_force_actuator(spec: mujoco.MjSpec, name: str) -> None:
    """Make the damper actuator ``name`` a plain force actuator (gain 1, force =
    ctrl) without the engine plugin: for a bench that applies a given force,
    or a baseline without the damper."""
    act = spec.actuator(name)
    if act.plugin.active:
        instance = spec.plugin(act.plugin.name)
        act.plugin.active = False
        if instance is not None and not any(a.plugin.active and a.plugin.name == instance.name
                                            for a in spec.actuators):
            spec.delete(instance)
    act.gaintype = mujoco.mjtGain.mjGAIN_FIXED
    act.gainprm[:3] = (1.0, 0.0, 0.0)
    act.biastype = mujoco.mjtBias.mjBIAS_NONE


def strip_to_mechanics(spec: mujoco.MjSpec) -> None:
    """Leave out what only draws or reports: geoms (none collide, inertias are
    explicit), sites, the drawn spatial tendon, sensors, textures, materials,
    lights and cameras; and skip collision and the constraint stage (there
    are no contacts).  The simulation reads its signals from the state; the
    renderer compiles the whole model.  (Compiling the textures alone took
    8 of the 9 ms of a build.)"""
    coil = [t for t in spec.tendons if t.name == 'coil']
    for group in (spec.sensors, spec.geoms, coil, spec.sites, spec.textures, spec.materials,
                  spec.lights, spec.cameras):
        for element in list(group):
            spec.delete(element)
    spec.option.disableflags |= (mujoco.mjtDisableBit.mjDSBL_CONTACT
                                 | mujoco.mjtDisableBit.mjDSBL_CONSTRAINT)
