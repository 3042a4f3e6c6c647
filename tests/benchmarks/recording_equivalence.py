"""Does another version of the package answer as this one does? ``recording_equivalence.py save FILE`` records
fit_recording's R, standard error, noise model, convergence and warnings on seeded records of every case of
chapter 7; ``recording_equivalence.py compare FILE`` fits them again and reports the differences.

Run ``save`` under the other version (``PYTHONPATH=/tmp/base``, a directory holding it, e.g.
``git archive main gyrograv | tar -x -C /tmp/base``) and ``compare`` under this one, or the other way
round. For each case: the fit of the mean record (a cold start, with the frequency scan) and of 10
records warm-started from it, as ``departures.study`` does (seed 5). A record differs when R or the
SE moves by more than 1e-6 of the SE, or the noise model's kind, the convergence or the number of
warnings changes. The cold fits of the mean records are also made with the solver's tolerance
(``recording.SOLVER_TOLERANCE``, 1e-10: R within 1e-5 SE of the tightest solution) tightened to 1e-14:
where two versions stop at different points of one minimum, those tight fits agree.
"""

from __future__ import annotations

import json
import sys
import warnings


def _fits(records: int = 10, seed: int = 5) -> dict:
    from gyrograv import departures as dp, recording as rc  # module names that hold in either layout

    chosen = {}
    real = getattr(rc, "_fit_joint", None)  # where the model choice lives in recording.py (as at 8c3745a)

    def capture(*args, **kwargs):  # the chosen noise model's parameters, which the Fit gives only in words
        out = real(*args, **kwargs)
        chosen["model"] = [out[1].kind, out[1].correlation_time, out[1].ratio]
        return out

    if real is not None:
        rc._fit_joint = capture

    def row(fit):
        return [fit.R, fit.standard_error, fit.noise_model.split(",")[0].split(":")[0], fit.converged, len(fit.warnings),
                chosen.get("model")]

    out = {}
    try:
        for case in list(dp.CASES) + list(dp.OUTSIDE_CASES):
            t, psi, period, _ = dp.recordings(case, records, seed=seed)
            mean = rc.fit_recording(psi.mean(axis=0), t, period=period)
            rows = [row(mean)]
            for record in psi:
                try:
                    rows.append(row(rc.fit_recording(record, t, period=period, start=mean)))
                except ValueError as exc:
                    rows.append(["refused", str(exc)[:60]])
            tight = None
            if hasattr(rc, "SOLVER_TOLERANCE"):
                tolerance = rc.SOLVER_TOLERANCE
                rc.SOLVER_TOLERANCE = 1e-14
                try:
                    tight = row(rc.fit_recording(psi.mean(axis=0), t, period=period))
                finally:
                    rc.SOLVER_TOLERANCE = tolerance
            out[case] = {"rows": rows, "tight mean": tight}
    finally:
        if real is not None:
            rc._fit_joint = real
    return out


def _compare(ref: dict, new: dict) -> int:
    worst, differing, compared = 0.0, 0, 0
    for case in ref:
        for i, (a, b) in enumerate(zip(ref[case]["rows"], new[case]["rows"])):
            compared += 1
            if "refused" in (a[0], b[0]):
                if a[0] != b[0]:
                    differing += 1
                    print(f"DIFFERS {case!r} record {i}: {a} -> {b}")
                continue
            se = a[1] if a[1] == a[1] else abs(a[0])
            dR, dS = abs(a[0] - b[0]) / se, (abs(a[1] - b[1]) / se if a[1] == a[1] else float(b[1] == b[1]))
            worst = max(worst, dR, dS)
            if dR > 1e-6 or dS > 1e-6 or a[2:5] != b[2:5]:
                differing += 1
                ma, mb = a[5], b[5]
                what = "the mean record (cold start)" if i == 0 else f"record {i}"
                print(f"DIFFERS {case!r} {what}: dR {dR:.2e} SE, dSE {dS:.2e} SE; noise {ma} -> {mb}; "
                      f"converged {a[3]} -> {b[3]}; warnings {a[4]} -> {b[4]}")
                if i == 0 and ref[case]["tight mean"] and new[case]["tight mean"]:
                    ta, tb = ref[case]["tight mean"], new[case]["tight mean"]
                    print(f"        at solver tolerance 1e-14 the two give R {ta[0]!r} and {tb[0]!r}: "
                          f"dR {abs(ta[0] - tb[0]) / ta[1]:.2e} SE, dSE {abs(ta[1] - tb[1]) / ta[1]:.2e} SE")
    print(f"records compared: {compared}; largest change of R or SE: {worst:.2e} SE; differing beyond 1e-6 SE "
          f"(or in noise model, convergence, warnings): {differing}")
    return differing


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    if len(argv) != 2 or argv[0] not in ("save", "compare"):
        print(__doc__)
        return 2
    warnings.simplefilter("ignore")
    fits = _fits()
    if argv[0] == "save":
        with open(argv[1], "w") as fh:
            json.dump(fits, fh)
        return 0
    with open(argv[1]) as fh:
        _compare(json.load(fh), fits)
    return 0


if __name__ == "__main__":
    sys.exit(main())
