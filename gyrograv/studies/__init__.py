"""Studies: Monte Carlo and sensitivity work on the estimators, for researchers.

- :mod:`gyrograv.studies.experiment`: the Monte Carlo studies of chapters 3-5 and ``run_tasks``;
- :mod:`gyrograv.studies.departures`: records outside the model's family (chapters 7 and 7b);
- :mod:`gyrograv.studies.sensitivity`: how the scenario-dependent verdicts move with the scenario.
"""
