"""ISO 8608 random roughness: class values, PSD of generated profiles, reproducibility.

Truth: ISO 8608:2016 Table 1 (geometric-mean G_d(n0) at n0 = 0.1 cycles/m, in 1e-6 m^3:
A 16, B 64, C 256, D 1024, E 4096, F 16384, G 65536, H 262144; fitted PSD
G_d(n) = G_d(n0) (n / n0)^-2), and Welch's PSD estimate (scipy) of the sampled profile.
"""

import numpy as np
import pytest
from scipy.signal import welch

from vbfmu.physics.road import ISO8608_CLASSES, ISO8608Road, iso8608_gd_n0, iso8608_psd

TABLE_1E6 = {"A": 16, "B": 64, "C": 256, "D": 1024, "E": 4096, "F": 16384, "G": 65536,
             "H": 262144}


def test_class_values_match_the_standard_table():
    for c, g in TABLE_1E6.items():
        assert iso8608_gd_n0(c) == pytest.approx(g * 1e-6, rel=1e-12)
    g = [iso8608_gd_n0(c) for c in ISO8608_CLASSES]
    # each class is 4 times the PSD, i.e. twice the amplitude, of the previous one
    assert np.allclose(np.sqrt(np.array(g[1:]) / g[:-1]), 2.0)
    assert iso8608_gd_n0("c") == iso8608_gd_n0("C")
    assert iso8608_psd(0.1, "C") == pytest.approx(256e-6)
    assert iso8608_psd(0.2, "C") == pytest.approx(64e-6)  # w = 2: a quarter per octave


@pytest.mark.parametrize("bad", ["I", "Z", "", "AB", "1"])
def test_unknown_class_is_an_error(bad):
    with pytest.raises(ValueError, match="allowed: A, B, C, D, E, F, G, H"):
        ISO8608Road(bad, seed=0, length=100.0)


def test_same_seed_same_road_other_seed_other_road():
    x = np.linspace(0.0, 300.0, 997)
    a = ISO8608Road("C", seed=42, length=300.0).elevation(x)
    b = ISO8608Road("C", seed=42, length=300.0).elevation(x)
    c = ISO8608Road("C", seed=43, length=300.0).elevation(x)
    assert np.array_equal(a, b)
    assert not np.allclose(a, c)


def test_band_variance_and_periodicity():
    road = ISO8608Road("D", seed=5, length=400.0, n_min=0.02, n_max=2.5, x_start=-50.0)
    assert road.n[0] == pytest.approx(0.02) and road.n[-1] == pytest.approx(2.5)
    # variance of the band-limited process: int G_d dn = G0 n0^2 (1/n_lo - 1/n_hi) over
    # the band the harmonics represent, [n_min - dn/2, n_max + dn/2]
    dn = 1.0 / road.length
    lo, hi = road.n[0] - dn / 2, road.n[-1] + dn / 2
    exact = iso8608_gd_n0("D") * 0.1**2 * (1 / lo - 1 / hi)
    assert road.variance() == pytest.approx(exact, rel=2e-3)
    # the sampled profile over one period has exactly that variance (Parseval)
    x = road.x_start + road.length * np.arange(8192) / 8192
    assert np.var(road.elevation(x)) == pytest.approx(road.variance(), rel=1e-9)
    # and repeats with period `length`, seamlessly
    xs = np.linspace(-80.0, 20.0, 501)
    assert np.allclose(road.elevation(xs), road.elevation(xs + road.length), atol=1e-12)
    assert np.allclose(road.slope(xs), road.slope(xs + 2 * road.length), atol=1e-10)


def test_fast_evaluation_matches_the_harmonic_sum():
    road = ISO8608Road("C", seed=9, length=120.0, n_max=3.0)
    x = np.random.default_rng(1).uniform(-100.0, 500.0, 3000)
    exact = road.harmonic_sum(x)
    assert np.max(np.abs(road.elevation(x) - exact)) < 1e-4 * np.std(exact)


def test_welch_psd_matches_the_class_psd_over_the_band():
    """PSD of generated class-C profiles (Welch, averaged over 8 seeds) within 5 % of
    G_d(n) = 256e-6 (n/0.1)^-2 m^3 in every octave band from 0.05 to 1.6 cycles/m."""
    length, dx = 1600.0, 0.05
    x = np.arange(0.0, length, dx)
    G = []
    for seed in range(8):
        road = ISO8608Road("C", seed=seed, length=length, n_min=0.01, n_max=3.0)
        n, g = welch(road.elevation(x), fs=1.0 / dx, window="hann", nperseg=8192,
                     noverlap=4096, detrend="constant")
        G.append(g)
    G = np.mean(G, axis=0)
    edges = 0.05 * 2.0 ** np.arange(6)  # 0.05, 0.1, ..., 1.6 cycles/m
    for lo, hi in zip(edges[:-1], edges[1:], strict=True):
        m = (n >= lo) & (n < hi)
        ratio = np.mean(G[m]) / np.mean(iso8608_psd(n[m], "C"))
        assert ratio == pytest.approx(1.0, abs=0.05), (lo, hi, ratio)
    # outside the band the profile has (almost) no power
    above = n > 4.0
    assert np.mean(G[above]) < 1e-3 * iso8608_psd(3.0, "C")
