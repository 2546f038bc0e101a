import cv2
import numpy as np
import pytest

from orchestrator.errors import MeasureError
from orchestrator.io.dump import read_dump
from orchestrator.measures.aor import angle_of_repose
from orchestrator.measures.image_aor import image_angle_of_repose, render_side_view
from tests.unit.synthetic import cone_heap, heap_photo


@pytest.mark.parametrize(("left", "right"), [(30.0, 30.0), (25.0, 35.0), (38.0, 33.0)])
def test_recovers_both_flanks_of_a_cluttered_blurred_photo(left, right):
    result = image_angle_of_repose(heap_photo(left, right))
    assert result.left_deg == pytest.approx(left, abs=1.0)
    assert result.right_deg == pytest.approx(right, abs=1.0)
    assert result.aor_deg == pytest.approx((left + right) / 2, abs=1.0)
    assert min(result.left_r2, result.right_r2) > 0.99


def test_a_bumpy_mound_with_a_rounded_crest_is_measured_on_its_straight_part():
    result = image_angle_of_repose(heap_photo(32.0, 32.0, rounded_px=35, bumpy_px=3.0, seed=9))
    assert result.aor_deg == pytest.approx(32.0, abs=1.0)


def test_a_light_heap_on_a_dark_background_is_found_too():
    result = image_angle_of_repose(255 - heap_photo(28.0, 34.0))
    assert result.left_deg == pytest.approx(28.0, abs=1.0)
    assert result.right_deg == pytest.approx(34.0, abs=1.0)


def test_roi_and_scale(tmp_path):
    photo = heap_photo(30.0, 30.0)
    full = image_angle_of_repose(photo, px_per_m=2000.0)
    cropped = image_angle_of_repose(photo, px_per_m=2000.0, roi=(0, 80, 900, 340))
    assert cropped.aor_deg == pytest.approx(full.aor_deg, abs=0.3)
    assert full.height_m == pytest.approx(full.height_px / 2000.0)
    with pytest.raises(MeasureError, match="not inside"):
        image_angle_of_repose(photo, roi=(0, 0, 2000, 10))


def test_an_image_without_a_heap_is_a_clear_error():
    blank = np.full((200, 300), 220, dtype=np.uint8)
    with pytest.raises(MeasureError):
        image_angle_of_repose(blank)


def test_a_rendered_synthetic_cone_agrees_with_the_particle_measure():
    heap = cone_heap(33.0)
    image = image_angle_of_repose(render_side_view(heap, px_per_m=4000.0), px_per_m=4000.0)
    assert image.aor_deg == pytest.approx(33.0, abs=1.0)
    assert image.aor_deg == pytest.approx(angle_of_repose(heap).aor_deg, abs=2.0)


def test_a_rendered_real_liggghts_heap_agrees_with_the_particle_measure(data_dir, tmp_path):
    """The same algorithm on a simulation as on a photo: 3000 spheres after a lift."""
    heap = read_dump(data_dir / "heap_3000.dump")
    picture = render_side_view(heap, px_per_m=4000.0)
    path = tmp_path / "heap.png"
    cv2.imwrite(str(path), picture)
    from orchestrator.measures.image_aor import load_image

    image = image_angle_of_repose(load_image(path), px_per_m=4000.0)
    assert image.aor_deg == pytest.approx(angle_of_repose(heap).aor_deg, abs=2.0)


def test_measure_photo_command_prints_the_angles(tmp_path, capsys):
    import json

    from orchestrator.cli.commands import main

    path = tmp_path / "lab.png"
    cv2.imwrite(str(path), heap_photo(31.0, 35.0))
    assert main(["measure-photo", str(path), "--px-per-m", "1500", "--format", "json"]) == 0
    measures = json.loads(capsys.readouterr().out)
    assert measures["aor_deg"] == pytest.approx(33.0, abs=1.0)
    assert measures["heap_height_m"] > 0
    assert main(["measure-photo", str(path), "--roi", "1,2,3"]) != 0


def test_a_workflow_target_can_be_a_photo(smoke_workflow, tmp_path):
    import yaml

    from orchestrator.workflow.load import load_workflow

    cv2.imwrite(str(tmp_path / "heap.png"), heap_photo(29.0, 29.0))
    data = yaml.safe_load(smoke_workflow.read_text())
    data["experiments"][0]["targets"] = {"aor_deg": {"photo": "heap.png", "error": 1.0}}
    path = tmp_path / "wf.yaml"
    path.write_text(yaml.safe_dump(data))
    target = load_workflow(path).experiments[0].targets["aor_deg"]
    assert target.value == pytest.approx(29.0, abs=1.0)
    assert target.measured_from.endswith("heap.png")
    again = load_workflow(load_workflow(path).model_dump(mode="json", exclude_unset=True))
    assert again.experiments[0].targets["aor_deg"].value == target.value
