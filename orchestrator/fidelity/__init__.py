"""Speed against accuracy: run a ladder of fidelities and pick the cheapest that answers.

DEM practice makes calibration affordable by modelling less: fewer particles, softer
particles, a longer time step, a looser settle criterion, a faster rig (chapter §1.5.2,
§1.5.5, Table 1.1). Each reduction costs accuracy somewhere, so demcal measures the
trade instead of guessing it (issue 8). A *rung* is a set of overrides by dotted path on
the workflow (``experiments.0.geometry.particles=300``); every rung runs with several
seeds through the sweep machinery (so runs are cached in the ledger), and is compared
with the most faithful rung of its *knob*. The recommendation is, per knob, the cheapest
rung (least engine work) whose every judged measure lies within its tolerance of the most
faithful rung, with all seeds complete and no ``overlap_too_large``.

``ladder`` says what to run (knobs, rungs, the default ladders), ``run`` runs it through
the sweep, ``judge`` compares each rung with its knob's most faithful rung, ``recommend``
picks per knob and estimates the knobs together, ``combination`` judges that combination
once run, and ``report`` writes fidelity.csv, fidelity.json, the charts (``plots``) and
the workflow copy with the recommendation applied.
"""
