"""Real recordings: a logger's file, its spikes and noise, fitted by any method into one result.

- :mod:`gyrograv.recordings.csvfile`: reading a logger's file, in the dialects real files come in;
- :mod:`gyrograv.recordings.spikes`: the spike finder;
- :mod:`gyrograv.recordings.noise`: the noise models (white, AR(1), random walk plus white);
- :mod:`gyrograv.recordings.diagnostics`: the plausibility checks of a record, and the diagnostics and
  warnings of a fit's residuals;
- :mod:`gyrograv.recordings.selection`: the signal and noise model chosen together, and the model
  uncertainty;
- :mod:`gyrograv.recordings.recording`: a recording as logged fitted into one result type, ``Fit``;
- :mod:`gyrograv.recordings.day`: a day of recordings, the files' R combined.
"""
