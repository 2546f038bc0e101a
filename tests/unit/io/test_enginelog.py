import pytest

from orchestrator.errors import ReadError
from orchestrator.io.enginelog import particle_steps, read_particle_steps

LOG = """\
Loop time of 0.00207017 on 1 procs for 1 steps with 500 atoms, finish time Mon Dec 14
DEMCAL_PHASE fill
Loop time of 1.79132 on 1 procs for 5716 steps with 500 atoms, finish time Mon Dec 14
  Loop time of 9 on 1 procs for 7 steps with 3 atoms (indented: not a run summary)
Loop time of 0.4 on 2 procs for 818 steps with 480 atoms, finish time Mon Dec 14
"""


def test_particle_steps_sum_steps_times_atoms_over_the_runs():
    assert particle_steps(LOG) == 1 * 500 + 5716 * 500 + 818 * 480
    assert particle_steps("no runs here") == 0


def test_a_missing_log_is_a_read_error(tmp_path):
    (tmp_path / "log.liggghts").write_text(LOG)
    assert read_particle_steps(tmp_path / "log.liggghts") == particle_steps(LOG)
    with pytest.raises(ReadError, match="does not exist"):
        read_particle_steps(tmp_path / "absent.log")
