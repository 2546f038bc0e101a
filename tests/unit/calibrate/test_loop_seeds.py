"""A set the calibrator asks for again is a fresh draw of the engine's scatter, not its
cached runs told twice (found in the staged gravel run: GSMC replicated its answer five
times, the same two runs were told ten times, and the surfaces took the copies for
independent draws, so a valley of equal measures read as one small 'unique' region)."""

from orchestrator.calibrate.loop import _point_runs, drive, fresh_seeds
from orchestrator.workflow.load import load_workflow
from tests.sweep_workflow import workflow_data

POINT = {"sliding_friction": 0.4, "rolling_friction": 0.2}
REPEATS = 2


class AsksTwice:
    """Asks POINT in two rounds, then one round with POINT twice; records what it is told."""

    def __init__(self):
        self.rounds = [[POINT], [POINT], [POINT, POINT]]
        self.told: list[float] = []
        self.observations: list = []

    @property
    def done(self) -> bool:
        return not self.rounds

    def ask(self):
        return [dict(p) for p in self.rounds.pop(0)] if self.rounds else []

    def tell(self, params, measures=None, *, failed=None):
        self.observations.append(params)
        self.told.append(measures["aor_deg"])


def engine_reads_its_seed(points, rung):
    """Every run 'measures' the engine seed it ran with."""
    first = rung.experiments[0].seed
    return {
        run_id: {"status": "complete", "measures": {"aor_deg": float(first + k)}}
        for point in points
        for k, _, run_id in _point_runs(rung, point, REPEATS)
    }


def test_a_set_asked_again_runs_on_seeds_it_has_not_used():
    workflow = load_workflow(workflow_data(design=None))
    calibrator = AsksTwice()
    assert drive(calibrator, workflow, engine_reads_its_seed, REPEATS)
    # seeds 1-2, then 3-4, then 5-6 and 7-8 for the two copies in one round
    assert calibrator.told == [1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0]


def test_the_first_ask_keeps_the_workflows_own_seeds():
    workflow = load_workflow(workflow_data(design=None))
    assert fresh_seeds(workflow, 0, REPEATS) is workflow
    later = fresh_seeds(workflow, 3, REPEATS)
    assert [e.seed for e in later.experiments] == [e.seed + 6 for e in workflow.experiments]
    ids = {run_id for _, _, run_id in _point_runs(workflow, POINT, REPEATS)}
    assert ids.isdisjoint(run_id for _, _, run_id in _point_runs(later, POINT, REPEATS))
