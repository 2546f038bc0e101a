import math

import numpy as np
import pytest
from numpy.testing import assert_allclose

from orchestrator.errors import ConfigError
from orchestrator.experiments import get_experiment
from orchestrator.experiments.discharge import DischargeOutputs, layout
from orchestrator.io.frame import ParticleFrame
from orchestrator.run.deck import render_text
from tests.unit.experiments.test_draw_down import area, stl_triangles
from tests.unit.synthetic_flow import (
    LATTICE_PACKING,
    discharge_series,
    packed_box,
    rig_spec,
    synthetic_outputs_discharge,
)

DISCHARGE = get_experiment("discharge")


def spec_for(radius=None, **geometry):
    return rig_spec("discharge", radius, **geometry)


def test_default_rig_scales_with_the_particle_diameter():
    small, large = layout(spec_for(0.0025)), layout(spec_for(0.005))
    for name in ("bin_width", "fill_height", "orifice_diameter", "catch_z"):
        assert_allclose(getattr(large, name), 2 * getattr(small, name))
    assert small.particles == large.particles
    assert DISCHARGE.scene(spec_for(), 1e-5).warnings == []


def test_bottom_and_shutter_close_the_bin_with_an_orifice_of_the_given_size():
    scene = DISCHARGE.scene(spec_for(bin_width=0.1, orifice_diameter=0.03), 1e-5)
    bottom = stl_triangles(scene.files["bottom.stl"])
    shutter = stl_triangles(scene.files["shutter.stl"])
    assert_allclose(area(bottom) + area(shutter), 0.1**2)
    assert_allclose(area(shutter), np.pi * 0.015**2, rtol=0.01)
    assert_allclose(np.abs(bottom[..., :2]).max(), 0.05)


def test_the_shutter_goes_after_the_fill_settles_and_the_bed_is_dumped_first():
    text, _, _ = render_text(spec_for())
    assert text.index("DEMCAL_SETTLED phase=fill") < text.index("write_dump all custom open.dump")
    assert text.index("write_dump all custom open.dump") < text.index("unfix shutter")
    assert "DEMCAL_DELETE" in text


def test_small_orifices_warn_and_impossible_ones_are_errors():
    warnings = DISCHARGE.scene(spec_for(orifice_diameter=0.02), 1e-5).warnings
    assert any("geometry.orifice_diameter" in w for w in warnings)
    with pytest.raises(ConfigError, match=r"geometry\.orifice_diameter"):
        layout(spec_for(bin_width=0.05, orifice_diameter=0.04))
    with pytest.raises(ConfigError, match=r"geometry\.fill_height"):
        layout(spec_for(fill_height=0.004))


def test_measures_of_a_synthetic_discharge():
    spec = spec_for()
    outputs = synthetic_outputs_discharge(spec)
    measures = DISCHARGE.evaluate(outputs, spec)
    assert measures["flowed"] is True
    assert_allclose(measures["mass_flow_rate_kg_s"], 0.2, rtol=1e-6)
    discharged = outputs.series["deleted_mass"][-1]
    assert_allclose(measures["discharge_time_s"], 0.02 + 0.95 * discharged / 0.2, rtol=0.01)
    assert_allclose(measures["bulk_density_kg_m3"], LATTICE_PACKING * 2500, rtol=0.05)
    assert_allclose(measures["mass_remaining_kg"], float(outputs.frame.masses.sum()))
    assert measures["particles_remaining"] + measures["particles_deleted"] == len(outputs.opened)


def test_an_arched_orifice_is_reported_not_raised():
    spec = spec_for()
    lay = layout(spec)
    half = lay.bin_width / 2
    bed = packed_box((-half, half), (-half, half), (0.0, lay.fill_height))
    total = float(bed.masses.sum())
    time, passed = discharge_series(0.2, 0.01 * total)
    outputs = DischargeOutputs(
        bed,
        bed,
        {"elapsed": time, "mass_bin": total - passed, "deleted_mass": passed},
        {"deleted": np.array([10.0]), "deleted_mass": passed[-1:]},
    )
    measures = DISCHARGE.evaluate(outputs, spec)
    assert measures["flowed"] is False
    assert measures["mass_flow_rate_kg_s"] == 0.0
    assert math.isnan(measures["discharge_time_s"])


def test_particles_resting_on_the_rim_of_a_drained_orifice_are_no_arch():
    spec = spec_for()
    lay = layout(spec)
    opened = synthetic_outputs_discharge(spec).opened
    ring_radius = lay.orifice_diameter / 2 + 0.55 * lay.diameter
    angles = np.linspace(0.0, 2 * np.pi, 24, endpoint=False)
    ring = np.column_stack(
        [
            ring_radius * np.cos(angles),
            ring_radius * np.sin(angles),
            np.full(24, lay.diameter / 2),
        ]
    )
    frame = ParticleFrame.from_arrays(ring, lay.diameter / 2, masses=np.full(24, 1e-4))
    total = float(opened.masses.sum())
    time, passed = discharge_series(0.2, total - 24e-4)
    outputs = DischargeOutputs(
        opened,
        frame,
        {"elapsed": time, "mass_bin": total - passed, "deleted_mass": passed},
        {"deleted": np.array([len(opened) - 24.0]), "deleted_mass": passed[-1:]},
    )
    assert DISCHARGE.evaluate(outputs, spec)["flowed"] is True
