"""StreamingRainflow on 1, 2 and 3 threads: every result bit-identical to one thread and to
the PyPI ``rainflow`` package's cycles, for channel counts that do not divide evenly."""
import numpy as np
import pytest
import rainflow as pypi_rainflow
from scipy import signal as sps

from bogie_common.channel_threads import ALIGN_CHANNELS, MIN_ITEMS_PER_THREAD
from bogie_fatigue import damage, mean_stress, sn
from bogie_fatigue.rainflow import StreamingRainflow

SUT = 490e6
MODEL = damage.FatigueModel(sn.shigley_estimate(SUT, reliability=0.99, continuation="haibach"),
                            mean_stress.MeanStressCorrection("goodman", sut=SUT))


def rough(rng, n, n_channels):
    """Filtered noise around a tensile mean [Pa], with a few plateaus (repeated values)."""
    b, a = sps.butter(2, 0.08)
    x = sps.lfilter(b, a, rng.standard_normal((n + 50, n_channels)), axis=0)[50:]
    x = np.round(120e6 + 900e6 * x, -5)
    return x


def pushed(x, threads, blocks, **kw):
    counter = StreamingRainflow(x.shape[1], model=MODEL, threads=threads, **kw)
    for block in np.array_split(x, blocks):
        counter.push(block)
    return counter


def assert_same_state(a, b):
    sa, sb = a.get_state(), b.get_state()
    assert sa.keys() == sb.keys()
    for key in sa:
        np.testing.assert_array_equal(sa[key], sb[key], err_msg=key)
    np.testing.assert_array_equal(a.damage, b.damage)
    np.testing.assert_array_equal(a.damage_with_residue, b.damage_with_residue)
    np.testing.assert_array_equal(a.max_range, b.max_range)


@pytest.mark.parametrize("n_channels", [1, 13, 37, 1101, 2500, 4500])
@pytest.mark.parametrize("threads", [2, 3])
def test_threads_give_the_single_thread_state_bit_for_bit(n_channels, threads):
    rng = np.random.default_rng(n_channels)
    n = max(400, 4 * MIN_ITEMS_PER_THREAD // n_channels)   # blocks large enough to run on the threads
    x = rough(rng, n, n_channels)
    one = pushed(x, 1, 3)
    many = pushed(x, threads, 3)
    assert many.threads == threads
    # shards per thread: several from 256 channels a shard (MIN_SHARD_CHANNELS)
    several = {(1101, 2): 4, (2500, 2): 8, (2500, 3): 9, (4500, 2): 8, (4500, 3): 12}
    assert len(many._shards) == several.get((n_channels, threads), min(threads, -(-n_channels // ALIGN_CHANNELS)))
    assert np.all(one.damage > 0)
    assert_same_state(one, many)


def test_threads_with_pool_growth_and_closure_overflow_inside_a_block():
    # Decaying oscillations grow every residue from a capacity of 2 within the block (the
    # shards stop, the pool is repacked between the threads' runs, they go on) and close
    # more cycles than a closure buffer holds.
    n, n_channels = 6000, 19
    k = np.arange(n)[:, None]
    x = (0.9995 ** k) * (-1.0) ** k * np.linspace(150e6, 250e6, n_channels) + 100e6
    x[n // 2:] = np.roll(x[n // 2:], 5, axis=1) * 0.5
    one = pushed(x, 1, 2, initial_capacity=2)
    for threads in (2, 3):
        many = pushed(x, threads, 2, initial_capacity=2)
        assert len(many._shards) == min(threads, 3)
        assert many.residue_lengths().max() > 1000
        assert_same_state(one, many)


@pytest.mark.parametrize("threads", [1, 2, 3])
def test_threaded_cycles_equal_the_pypi_rainflow_package(threads):
    rng = np.random.default_rng(threads)
    n_channels = 21
    x = rough(rng, 3 * MIN_ITEMS_PER_THREAD // 7, n_channels)
    counter = StreamingRainflow(n_channels, record_cycles=True, model=MODEL, threads=threads)
    for block in np.array_split(x, 4):
        counter.push(block)
    for c in range(n_channels):
        theirs = np.array([row[:3] for row in pypi_rainflow.extract_cycles(x[:, c])])
        res = counter.residue(c)
        half = np.column_stack([np.abs(np.diff(res)), 0.5 * (res[:-1] + res[1:]), np.full(res.size - 1, 0.5)])
        ours = np.vstack([counter.cycles(c), half])
        np.testing.assert_array_equal(ours[np.lexsort(ours.T[::-1])], theirs[np.lexsort(theirs.T[::-1])])


@pytest.mark.parametrize("threads", [2, 3])
def test_a_nan_in_any_shard_refuses_the_block_on_every_thread(threads):
    rng = np.random.default_rng(5)
    n_channels = 37
    x = rough(rng, 2 * MIN_ITEMS_PER_THREAD, n_channels)
    counter = pushed(x[:100], threads, 1)
    before = counter.get_state()
    bad = x[100:].copy()
    bad[-1, n_channels - 1] = np.inf       # the last shard's last channel
    with pytest.raises(ValueError, match=f"NaN or Inf at sample {bad.shape[0] - 1}, channel {n_channels - 1}"):
        counter.push(bad)
    after = counter.get_state()
    assert all(np.array_equal(before[k], after[k]) for k in before)
    counter.push(x[100:])
    assert_same_state(counter, pushed(x, 1, 1))


def test_thread_count_is_checked():
    with pytest.raises(ValueError, match="threads"):
        StreamingRainflow(4, threads=-1)
    assert StreamingRainflow(4, threads=0).threads >= 1


@pytest.mark.parametrize("threads", [1, 2, 3])
def test_float32_blocks_count_like_the_same_values_in_float64(threads):
    # float32 input is counted without conversion; every float32 is a float64 exactly, so the
    # state equals that of the converted blocks bit for bit, also when the dtype changes
    # between blocks (a float64 block's last values need not be float32 values).
    rng = np.random.default_rng(11)
    x = rough(rng, 2 * MIN_ITEMS_PER_THREAD // 10, 37).astype(np.float32)
    blocks = np.array_split(x, 5)
    as32 = StreamingRainflow(37, model=MODEL, threads=threads, record_cycles=True)
    as64 = StreamingRainflow(37, model=MODEL, threads=threads, record_cycles=True)
    for k, block in enumerate(blocks):
        mixed = block if k != 2 else block.astype(np.float64) + 0.1   # not a float32 value
        as32.push(mixed)
        as64.push(np.asarray(mixed, dtype=np.float64))
    assert_same_state(as32, as64)
    for c in (0, 36):
        np.testing.assert_array_equal(as32.cycles(c), as64.cycles(c))


@pytest.mark.parametrize("dtype", [np.float64, np.float32])
@pytest.mark.parametrize("threads", [1, 2, 3])
def test_check_gets_the_blocks_largest_magnitude_before_anything_changes(threads, dtype):
    # The kernel's first pass finds max |value| on the shards' threads; it must be numpy's,
    # for the first block (its row 0 is the starting point, not scanned) and the next ones,
    # and whatever ``check`` raises must leave the counter as it was.
    rng = np.random.default_rng(21)
    n_channels = 1101
    x = (rough(rng, 4 * MIN_ITEMS_PER_THREAD // n_channels, n_channels) - 120e6).astype(dtype)
    x[0, 700] = -2e9                     # the largest magnitude in the first block's row 0
    blocks = np.array_split(x, 3)
    counter = StreamingRainflow(n_channels, model=MODEL, threads=threads)
    for block in blocks:
        seen = []
        counter.push(block, check=seen.append)
        assert seen == [float(np.abs(block).max())]
    before = counter.get_state()

    def refuse(peak):
        raise RuntimeError(f"refused at {peak}")

    with pytest.raises(RuntimeError, match="refused"):
        counter.push(blocks[1], check=refuse)
    bad = blocks[1].copy()
    bad[5, n_channels - 1] = np.nan
    seen = []
    with pytest.raises(ValueError, match=f"NaN or Inf at sample 5, channel {n_channels - 1}"):
        counter.push(bad, check=seen.append)
    assert len(seen) == 1 and np.isnan(seen[0])
    after = counter.get_state()
    assert all(np.array_equal(before[k], after[k]) for k in before)
    counter.push(blocks[1])
    assert_same_state(counter, pushed(np.vstack(blocks + [blocks[1]]), 1, 1))


@pytest.mark.parametrize("threads", [1, 2, 3])
def test_a_bound_refuses_in_the_kernel_and_calls_check_only_then(threads):
    # push(..., max_abs): a good block is scanned and counted in one call of the kernel (no
    # check); one beyond the bound, or with a NaN, gets check(its peak) first, state unchanged
    # if check raises, and is counted as without the bound if it does not.
    rng = np.random.default_rng(9)
    n_channels = 1101
    x = rough(rng, 3 * MIN_ITEMS_PER_THREAD // 100, n_channels)
    blocks = np.array_split(x, 3)
    bound = float(np.abs(blocks[0]).max()) + 1.0
    peaks = []

    def refuse(peak):
        peaks.append(peak)
        raise RuntimeError("refused")

    counter = StreamingRainflow(n_channels, model=MODEL, threads=threads)
    counter.push(blocks[0], refuse, max_abs=bound)
    assert peaks == []
    before = counter.get_state()
    high = blocks[1].copy()
    high[7, n_channels - 1] = 2 * bound
    for bad, peak in ((high, 2 * bound), (np.where(high == high[3, 2], np.nan, high), None)):
        with pytest.raises(RuntimeError, match="refused"):
            counter.push(bad, refuse, max_abs=bound)
        assert peaks.pop() == peak if peak is not None else np.isnan(peaks.pop())
        after = counter.get_state()
        assert all(np.array_equal(before[k], after[k]) for k in before)
    counter.push(high, peaks.append, max_abs=bound)        # check lets it through: counted
    assert peaks == [2 * bound]
    counter.push(blocks[2], refuse, max_abs=np.inf)
    reference = StreamingRainflow(n_channels, model=MODEL, threads=1)
    for block in (blocks[0], high, blocks[2]):
        reference.push(block)
    assert_same_state(counter, reference)
