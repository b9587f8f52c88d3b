"""``rfseek.draws``: ``draw_index`` as the planner draws it (``rng.integers(0, n)``, draw for
draw), and ``skip_uniforms``'s jump of the PCG64 stream (the same state as drawing them)."""

from __future__ import annotations

import numba as nb
import numpy as np
import numpy.typing as npt
import pytest

from rfseek.draws import draw_index, lcg128_advance, skip_uniforms, stream_jumps


@nb.njit(cache=True)
def _mixed(rng: np.random.Generator, n: int, below: bool) -> npt.NDArray[np.int64]:
    """Bounded integers (1 ≤ bound ≤ 13) interleaved with uniforms, as the planner draws."""
    out = np.empty(n, dtype=np.int64)
    for i in range(n):
        if i % 3 == 0:
            out[i] = np.int64(rng.random() * 2**40)
        elif below:
            out[i] = draw_index(rng, 1 + i % 13)
        else:
            out[i] = rng.integers(0, 1 + i % 13)
    return out


def test_draw_index_matches_rng_integers_in_numba_and_numpy() -> None:
    fast = _mixed(np.random.default_rng(3), 30_000, True)
    numba_own = _mixed(np.random.default_rng(3), 30_000, False)
    rng = np.random.default_rng(3)
    numpy_own = [
        int(rng.random() * 2**40) if i % 3 == 0 else int(rng.integers(0, 1 + i % 13))
        for i in range(30_000)
    ]
    np.testing.assert_array_equal(fast, numba_own)
    np.testing.assert_array_equal(fast, numpy_own)
    assert set(fast[1::3]) == set(range(13))  # every value of the widest bound is drawn


def test_draw_index_one_draws_nothing() -> None:
    rng, fresh = np.random.default_rng(9), np.random.default_rng(9)
    assert draw_index(rng, 1) == 0
    assert rng.random() == fresh.random()


@nb.njit(cache=True)
def _skip_between_draws(
    rng: np.random.Generator, n: int, jumps: bool, bound: int
) -> npt.NDArray[np.int64]:
    """Bounded draws (they keep half of a 64-bit output for the next one) with ``n``
    uniforms skipped after each, then a last draw."""
    out = np.empty(8, dtype=np.int64)
    for i in range(8):
        out[i] = draw_index(rng, bound)
        skip_uniforms(rng, n + i % 3, jumps)
    return out


@pytest.mark.parametrize("n", [0, 1, 2, 5, 920, 100_000])
def test_skip_uniforms_jump_is_drawing_them(n: int) -> None:
    jumped, drawn, numpy_own = (np.random.default_rng(17) for _ in range(3))
    a = _skip_between_draws(jumped, n, stream_jumps(jumped), 13)
    b = _skip_between_draws(drawn, n, False, 13)
    c = []
    for i in range(8):
        c.append(int(numpy_own.integers(0, 13)))
        numpy_own.random(n + i % 3)
    np.testing.assert_array_equal(a, b)
    np.testing.assert_array_equal(a, c)
    # the whole state: the 128-bit LCG and the half word kept for the next bounded draw
    assert jumped.bit_generator.state == drawn.bit_generator.state
    assert jumped.bit_generator.state == numpy_own.bit_generator.state


@pytest.mark.parametrize("n", [1, 3, 2**33 + 5, 2**63 - 1])
def test_lcg128_advance_is_numpy_pcg64_advance(n: int) -> None:
    bit_gen = np.random.PCG64(np.random.SeedSequence(4))
    inner = bit_gen.state["state"]
    state, inc = int(inner["state"]), int(inner["inc"])
    words = np.array([state & 2**64 - 1, state >> 64, inc & 2**64 - 1, inc >> 64], dtype=np.uint64)
    lcg128_advance(words, n)
    bit_gen.advance(n)
    assert int(words[0]) | int(words[1]) << 64 == bit_gen.state["state"]["state"]
    assert int(words[2]) | int(words[3]) << 64 == inc  # the stream is unchanged


def test_stream_jumps_only_for_numpy_pcg64() -> None:
    class Sub(np.random.PCG64):
        pass

    assert stream_jumps(np.random.default_rng(1))
    for bit_gen in (np.random.PCG64DXSM(1), np.random.MT19937(1), np.random.Philox(1), Sub(1)):
        rng, fresh = np.random.Generator(bit_gen), np.random.Generator(type(bit_gen)(1))
        assert not stream_jumps(rng)
        skip_uniforms(rng, 7, stream_jumps(rng))  # drawn: the same as 7 uniforms
        fresh.random(7)
        assert rng.random() == fresh.random()
        compiled = _skip_between_draws(rng, 4, stream_jumps(rng), 5)
        numpy_own = []
        for i in range(8):
            numpy_own.append(int(fresh.integers(0, 5)))
            fresh.random(4 + i % 3)
        np.testing.assert_array_equal(compiled, numpy_own)
        assert rng.random() == fresh.random()
