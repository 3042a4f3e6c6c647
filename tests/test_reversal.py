"""gyrograv.reversal: turning-point readings (every accepted form and every refusal), the reductions
against values computed by hand from the Williams & Belling (1967) table, and the coverage of
their standard errors on simulated damped runs."""

import math
from fractions import Fraction
from pathlib import Path

import numpy as np
import pytest

from gyrograv.estimators import reversal as rv
from gyrograv.units import ARCSEC

ROOT = Path(__file__).resolve().parent.parent
SHARED = ROOT.parent / "shared" / "data" / "williams-belling-1967"
DEG = math.pi / 180


def sexagesimal(d, m, s):
    return (d + m / 60 + s / 3600) * DEG


# --- parsing ------------------------------------------------------------------------------------

@pytest.mark.parametrize("text, expected", [
    ("179.01.56", sexagesimal(179, 1, 56)),
    ("179.1.5", sexagesimal(179, 1, 5)),
    ("0.00.00", 0.0),
    ("-0.30.00", -0.5 * DEG),
    ("179.01.56.5", sexagesimal(179, 1, 56.5)),
    ("179°01'56\"", sexagesimal(179, 1, 56)),
    ("179° 01' 56\"", sexagesimal(179, 1, 56)),
    ("179°01′56″", sexagesimal(179, 1, 56)),
    ("179°01'56.25\"", sexagesimal(179, 1, 56.25)),
    ("179°01'56''", sexagesimal(179, 1, 56)),
    ("179°01'", sexagesimal(179, 1, 0)),
    ("179°", 179 * DEG),
])
def test_sexagesimal_forms(text, expected):
    assert rv.parse_angle(text) == pytest.approx(expected, rel=0, abs=1e-15)
    assert rv.parse_angle(text, "deg") == pytest.approx(expected, rel=0, abs=1e-15)  # units do not change them


@pytest.mark.parametrize("text, units, expected", [
    ("179.0322", "deg", 179.0322 * DEG), ("12.5", "arcsec", 12.5 * ARCSEC), ("-3", "arcmin", -3 * 60 * ARCSEC),
    ("3.1", "rad", 3.1), ("1e2", "arcsec", 100 * ARCSEC),
])
def test_decimal_readings_need_units(text, units, expected):
    assert rv.parse_angle(text, units) == pytest.approx(expected, rel=1e-15)
    with pytest.raises(ValueError, match="decimal number: give its units"):
        rv.parse_angle(text)


@pytest.mark.parametrize("text, match", [
    ("179.60.00", "minutes 60 must be below 60"), ("179.01.60", "seconds 60 must be below 60"),
    ("179°75'00\"", "minutes 75"), ("179°01'60.0\"", "seconds 60.0"), ("179.01.56x", "not an angle"),
    ("", "not an angle"), ("L", "not an angle"), ("179.001.56", "not an angle"),
])
def test_malformed_angles_are_refused(text, match):
    with pytest.raises(ValueError, match=match):
        rv.parse_angle(text)


def test_unknown_units_are_refused():
    with pytest.raises(ValueError, match="units must be one of"):
        rv.parse_angle("1.5", "grad")


@pytest.mark.parametrize("angle, digits, text", [
    (sexagesimal(180, 10, 6.57), 1, "180°10'06.6\""), (sexagesimal(180, 10, 43.25), 2, "180°10'43.25\""),
    (sexagesimal(359, 59, 59.96), 1, "0°00'00.0\""), (-0.5 * DEG, 0, "359°30'00\""), (math.nan, 1, "n/a"),
])
def test_format_dms(angle, digits, text):
    assert rv.format_dms(angle, digits) == text


# --- reading files ------------------------------------------------------------------------------

THREE = ["179.01.56", "181.17.26", "179.06.05", "181.12.59", "179.11.16"]


def test_the_shared_file_reads_with_its_header_and_comments():
    tp = rv.read_turning_points(rv.data_path())
    assert len(tp) == 20 and tp.sides == ("L", "R") * 10 and tp.times is None
    assert tp.lines[0] == 5  # three comment lines and the header before it
    assert tp.readings[0] == pytest.approx(sexagesimal(179, 1, 56), abs=1e-15)
    assert tp.readings[-1] == pytest.approx(sexagesimal(181, 3, 2), abs=1e-15)


@pytest.mark.parametrize("text", [
    "\n".join(THREE) + "\n",
    "\n".join(f"{s}\t{r}" for s, r in zip("LRLRL", THREE)) + "\n",
    "\n".join(f"{s} {r}" for s, r in zip(["left", "right", "left", "right", "left"], THREE)) + "\n",
    "reading;side\n" + "\n".join(f"{r};{s}" for s, r in zip("LRLRL", THREE)) + "\n",
    "time,side,reading\n" + "\n".join(f"{10 + 3 * i},{s},{r}" for i, (s, r) in enumerate(zip("LRLRL", THREE))) + "\n",
    "\n".join(f"10:{3 * i:02d}:15 {s} {r}" for i, (s, r) in enumerate(zip("LRLRL", THREE))) + "\n",
    "\n".join(f"{20.5 * i} {r}" for i, r in enumerate(THREE)) + "\n",
    "# a comment\n\n" + "\n".join(r.replace(".", "°", 1).replace(".", "'", 1) + '"' for r in THREE) + "\n",
])
def test_accepted_layouts_give_the_same_readings(text):
    tp = rv.read_turning_points(text)
    expected = [rv.parse_angle(r) for r in THREE]
    assert np.allclose(tp.readings, expected, rtol=0, atol=1e-15)


def test_times_and_sides_are_kept():
    text = "\n".join(f"10:{3 * i:02d}:15 {s} {r}" for i, (s, r) in enumerate(zip("RLRLR", ["1.00.00", "0.59.00"] * 2 + ["1.00.00"])))
    tp = rv.read_turning_points(text + "\n")
    assert tp.sides == tuple("RLRLR")
    assert np.array_equal(tp.times, 36000 + 15 + 180 * np.arange(5))


def test_decimal_readings_with_units():
    tp = rv.read_turning_points("10.5\n-10.0\n10.25\n", units="arcmin")
    assert np.allclose(tp.readings / (60 * ARCSEC), [10.5, -10.0, 10.25], rtol=1e-15)


def test_a_run_across_north_stays_continuous():
    tp = rv.read_turning_points("359.00.00\n1.00.00\n359.10.00\n0.50.00\n")
    assert np.allclose(np.degrees(tp.readings), [359, 361, 359 + 1 / 6, 360 + 5 / 6], rtol=0, atol=1e-12)
    assert rv.format_dms(rv.fit_schuler(tp).R, 0).startswith("0°")


@pytest.mark.parametrize("text, match", [
    ("179.01.56\n181.17.26\n179.61.05\n", "line 3: reading '179.61.05': minutes 61"),
    ("179.01.56\n181.17.26\n179.06.60\n", "line 3: .*seconds 60"),
    ("L 179.01.56\nR 181.17.26\nR 179.06.05\n", "line 3: side R follows R: the sides must alternate"),
    ("179.01.56\n181.17.26\n181.20.00\n179.06.05\n", "line 3: readings do not alternate"),
    ("179.01.56\n181.17.26\n181.17.26\n", "line 3: reading equals the one before"),
    ("R 179.01.56\nL 181.17.26\nR 179.06.05\nL 179.00.00\nR 181.00.00\n", "line 4: readings do not alternate"),
    ("179.01.56\n181.17.26\n", "2 reading\\(s\\); the reversal-point method needs at least three"),
    ("# only a comment\n\n", "no readings"),
    ("179.01.56\n181.17.26 L\n179.06.05\n", "line 2: 2 fields, the lines before have 1"),
    ("reading,colour\n179.01.56,red\n", "unknown column"),
    ("side\nL\nR\nL\n", "one reading column"),
    ("reading,side\n179.01.56\n", "line 2: 1 fields, the header names 2"),
    ("179.01.56 X\n181.17.26 Y\n179.06.05 X\n", "line 1: cannot tell the columns"),
    ("10 179.01.56\n9 181.17.26\n11 179.06.05\n", "line 2: time does not increase"),
    ("10:61:00 179.01.56\n10:62:00 181.17.26\n10:63:00 179.06.05\n", "line 1: time '10:61:00'"),
    ("179.0156\n181.1726\n179.0605\n", "line 1: reading '179.0156' is a decimal number"),
])
def test_refusals_name_the_line(text, match):
    with pytest.raises(ValueError, match=match):
        rv.read_turning_points(text)


def test_missing_file_and_bad_encoding(tmp_path):
    with pytest.raises(ValueError, match="no such file"):
        rv.read_turning_points(tmp_path / "absent.csv")
    path = tmp_path / "latin.txt"
    path.write_bytes("179°01'56\"\n181°17'26\"\n179°06'05\"\n".encode("latin-1"))
    with pytest.raises(ValueError, match="cannot be decoded as utf-8"):
        rv.read_turning_points(path)
    assert len(rv.read_turning_points(path, encoding="latin-1")) == 3


# --- the shared table, by hand ------------------------------------------------------------------

def arcsec_from_180(x):
    return (np.asarray(x) - math.pi) / ARCSEC


def hand_readings():
    """The 20 readings in whole arcseconds from 180°, as integers: d*3600 + m*60 + s - 648000."""
    rows = [line.split(",")[2] for line in rv.data_path().read_text().splitlines()[4:]]
    return [int(d) * 3600 + int(m) * 60 + int(s) - 648000 for d, m, s in (r.split(".") for r in rows)]


def test_the_hand_conversion_is_the_readers():
    assert np.allclose(arcsec_from_180(rv.read_turning_points(rv.data_path()).readings), hand_readings(), rtol=0, atol=1e-9)


def test_first_schuler_mean_by_hand():
    # (179°01'56" + 2 x 181°17'26" + 179°06'05") / 4 = (644516 + 1305292 + 644765) / 4 = 648643.25" = 180°10'43.25"
    N = rv.schuler_means(rv.read_turning_points(rv.data_path()))
    assert arcsec_from_180(N[0]) == pytest.approx(643.25, abs=1e-9)


def test_the_fourteen_printed_means_and_the_printed_mean():
    a = hand_readings()
    by_hand = [Fraction(a[k] + 2 * a[k + 1] + a[k + 2], 4) for k in range(18)]
    computed = arcsec_from_180(rv.schuler_means(rv.read_turning_points(rv.data_path())))
    assert np.allclose(computed, [float(x) for x in by_hand], rtol=0, atol=1e-8)
    printed = arcsec_from_180(rv.read_printed_table()["schuler_mean"])
    assert np.isnan(printed[14:]).all() and not np.isnan(printed[:14]).any()
    # the printing's rounding to whole seconds (halves rounded to even), plus 1e-6'' for the round trip through
    # radians (angles near pi carry 4e-16 rad = 1e-10'' of rounding)
    assert np.max(np.abs(computed[:14] - printed[:14])) <= 0.5 + 1e-6
    # Schuler's multi-point weights are the mean of the Schuler means, and the printed weighted mean is 180°10'06"
    multipoint = sum(by_hand) / 18
    w = [1, 3] + [4] * 16 + [3, 1]
    assert multipoint == Fraction(sum(wi * ai for wi, ai in zip(w, a)), 4 * 18)
    R = rv.fit_schuler(rv.read_turning_points(rv.data_path())).R
    assert arcsec_from_180(R) == pytest.approx(float(multipoint), abs=1e-8)
    assert abs(arcsec_from_180(R) - 606) <= 1


def test_the_printed_even_positions_are_means_of_their_neighbours():
    t = rv.read_printed_table()
    for side in ("left", "right"):
        col = arcsec_from_180(t[side])
        assert np.max(np.abs(col[1:-1:2] - (col[:-2:2] + col[2::2]) / 2)) <= 0.5 + 1e-6  # as above


def test_half_swings_are_the_readmes():
    h = np.abs(np.diff(hand_readings()))
    assert list(h[:6]) == [8130, 7881, 7614, 7303, 6987, 6901] and h[-1] == 6403


def test_multipoint_weights():
    assert np.allclose(rv.multipoint_weights(3) * 4, [1, 2, 1])
    assert np.allclose(rv.multipoint_weights(7) * 20, [1, 3, 4, 4, 4, 3, 1])
    for n in (3, 4, 10, 41):
        assert rv.multipoint_weights(n).sum() == pytest.approx(1.0, abs=1e-15)
    with pytest.raises(ValueError, match="n must be an integer >= 3"):
        rv.multipoint_weights(2)


def test_the_package_copy_is_the_shared_data_unchanged():
    if not SHARED.is_dir():
        pytest.skip("no ../shared beside the repository")
    for name in ("README.md", "turning_points.csv", "table_as_printed.csv"):
        assert rv.data_path(name).read_bytes() == (SHARED / name).read_bytes(), name


# --- the reductions on simulated runs -----------------------------------------------------------

def test_noise_free_damped_run_is_recovered_exactly():
    a = rv.simulate_readings(15, R=3.0, A=-0.02, q=0.97, noise_sd=0.0, rng=np.random.default_rng(0))
    fit = rv.fit_damped(a)
    assert fit.R == pytest.approx(3.0, abs=1e-12)
    assert fit.parameters["q"] == pytest.approx(0.97, abs=1e-9)
    assert fit.parameters["A"] == pytest.approx(-0.02, rel=1e-7)
    # the Schuler mean of a geometric swing errs by (1 - q)^2 / 4 of the amplitude, alternating: its mean by far less
    assert abs(rv.fit_schuler(a).R - 3.0) < 0.02 * 0.03 ** 2 / 4


def test_too_few_readings():
    a = rv.simulate_readings(4, q=0.99, rng=np.random.default_rng(1))
    fit = rv.fit_schuler(a[:3])
    assert math.isinf(fit.standard_error) and "no standard error" in fit.warnings[0]
    assert math.isinf(rv.fit_schuler(a).standard_error)
    assert rv.fit_damped(a).dof == 1
    with pytest.raises(ValueError, match="at least 4 needed"):
        rv.fit_damped(a[:3])
    with pytest.raises(ValueError, match="1-d array of finite"):
        rv.fit_schuler([1.0, np.nan, 2.0])


def wilson(k, n, z=1.96):
    p = k / n
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / (1 + z * z / n)
    return centre - half, centre + half


@pytest.mark.parametrize("fit", [rv.fit_schuler, rv.fit_damped], ids=["schuler", "damped"])
def test_coverage_on_simulated_damped_runs(fit):
    """+/-2 SE covers the truth in >= 90 % of seeded runs of 10-40 turning points with 5-20'' of white
    reading error (q 0.95-0.999 per half-swing, 1.5° swing). 400 runs: the share's 95 % Wilson interval
    must reach 90 % (not significantly below it) and the share must stay below 99 % (an inflated standard
    error would cover nearly always). What is expected: about 93-94 % (t with n - 3 or n - 4 degrees of
    freedom at 2, and 5 % of runs sent to the long-run standard error by the whiteness test)."""
    rng = np.random.default_rng(24)
    inside, runs = 0, 400
    for _ in range(runs):
        n = int(rng.integers(10, 41))
        R = math.pi + rng.uniform(-0.01, 0.01)
        a = rv.simulate_readings(n, R=R, A=math.radians(1.5) * rng.choice([-1, 1]), q=rng.uniform(0.95, 0.999),
                                 noise_sd=rng.uniform(5, 20) * ARCSEC, rng=rng)
        est = fit(a)
        inside += abs(est.R - R) <= 2 * est.standard_error
    low, high = wilson(inside, runs)
    assert high >= 0.90, f"coverage {inside / runs:.3f} (95 % interval {low:.3f}-{high:.3f})"
    assert inside / runs < 0.99


def test_a_level_step_is_flagged_and_the_standard_error_follows_it():
    """A run like the real one: the equilibrium drops by 50'' after the sixth reading. The residuals
    are not white, the result warns, and its standard error is the long-run one."""
    rng = np.random.default_rng(5)
    a = rv.simulate_readings(20, R=0.0, q=0.99, noise_sd=3 * ARCSEC, rng=rng)
    a[6:] -= 50 * ARCSEC
    for fit in (rv.fit_schuler, rv.fit_damped):
        est = fit(a)
        assert est.correlated and est.warnings and "not white" in est.warnings[0]
        assert est.standard_error == est.standard_error_correlated
        assert est.standard_error_white > 0 and math.isfinite(est.standard_error)
    white = rv.fit_schuler(rv.simulate_readings(20, q=0.99, noise_sd=3 * ARCSEC, rng=np.random.default_rng(6)))
    assert not white.warnings and white.standard_error == white.standard_error_white


def test_summary_and_interface():
    est = rv.fit_schuler(rv.read_turning_points(rv.data_path()))
    text = est.summary()
    assert "180°10'06.6\"" in text and "warning" in text
    assert repr(est).startswith("TurningPointEstimate(method='schuler'")
    with pytest.raises(ValueError, match="fit no curve"):
        est.fitted([0.0])


def test_data_path_refuses_other_names():
    with pytest.raises(ValueError, match="name must be"):
        rv.data_path("other.csv")


def test_multipoint_weights_sum_of_squares_by_hand():
    # (1 + 9 + 16 (K - 2) + 9 + 1) / (4 K)^2 = (16 K - 12) / (16 K^2) for K = n - 2 >= 2 Schuler means
    for n in (4, 5, 12, 40):
        K = n - 2
        c = rv.multipoint_weights(n)
        assert c @ c == pytest.approx((16 * K - 12) / (16 * K * K), rel=1e-14)


def test_each_schuler_mean_carries_six_sixteenths_of_the_reading_variance_when_white():
    est = rv.fit_schuler(rv.simulate_readings(30, q=0.99, noise_sd=10 * ARCSEC, rng=np.random.default_rng(3)))
    assert not est.correlated
    s = est.standard_error_white / math.sqrt(float(est.weights @ est.weights))  # the reading error's estimate
    assert np.allclose(est.schuler_se, s * math.sqrt(6) / 4, rtol=1e-12)
    assert 5 * ARCSEC < s < 15 * ARCSEC  # 10'' simulated; 26 degrees of freedom


def test_simulated_correlated_reading_errors():
    rng = np.random.default_rng(7)
    e = np.concatenate([rv.simulate_readings(400, A=0.0, noise_sd=1.0, correlation=0.7, rng=rng) for _ in range(20)])
    # the marginal sd of 8000 errors (standard error about 0.014) and the lag-1 correlation of one series of 400
    # (about 0.04), each within a few standard errors
    assert np.std(e) == pytest.approx(1.0, abs=0.06)
    assert np.corrcoef(e[1:400], e[:399])[0, 1] == pytest.approx(0.7, abs=0.1)
    with pytest.raises(ValueError, match="correlation must lie in"):
        rv.simulate_readings(10, correlation=1.0, rng=rng)
