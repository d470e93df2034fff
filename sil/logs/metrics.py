"""Tracking metrics in Python, with SPEC's sequential formula (same bits as navctl_mse in C)."""
import math
from typing import Iterable, Tuple


def mse_and_max(errors: Iterable[float], divisor: float) -> Tuple[float, float]:
    """(sum of e*e in order) / divisor and max |e|; errors e[2..K+1] of one iteration, divisor K."""
    total = 0.0
    peak = 0.0
    count = 0
    for e in errors:
        e = float(e)
        total = total + e * e
        a = math.fabs(e)
        if a > peak:
            peak = a
        count += 1
    if count == 0 or not divisor > 0:
        raise ValueError("mse needs at least one error and a positive divisor")
    return total / divisor, peak


def recompute_iterations(res: dict, states: dict, ended: list, K: int) -> None:
    """The per-iteration check of a run's log (sil.track.analyse, its CAN twin): for each
    iteration the node ended, ended = [(n, node mse, node max |e|), ...], whose states
    1..K+1 are all in states = {n: {k: (y, yd)}}, appends the MSE and max |e| of
    e[k] = yd[k] - y[k] (SPEC's sequential formula) to res["mse"] and res["max_abs_e"];
    res["node_mse_agrees"]: every ended iteration complete and equal to the node's bit for
    bit (None when none ended)."""
    agrees = True
    for n, node_mse, node_max in ended:
        it = states.get(n, {})
        if not all(k in it for k in range(1, K + 2)):
            agrees = False
            continue
        errors = (it[k - 1][1] - it[k][0] for k in range(2, K + 2))  # e[k] = yd[k] - y[k]
        mse, mx = mse_and_max(errors, float(K))
        res["mse"].append(mse)
        res["max_abs_e"].append(mx)
        agrees = agrees and mse == node_mse and mx == node_max
    res["node_mse_agrees"] = agrees if ended else None


def recompute_iterations_m(res: dict, states: dict, ended: list, K: int, m: int) -> None:
    """recompute_iterations for m >= 2 channels (states {n: {k: (y[m], yd[m])}}): SPEC 6.10's
    MSE over all channels (the sum over k = 2..K+1, within k over the channels, of e^2, over
    m*K; max |e| over both) into res["mse"], res["max_abs_e"], and each channel's MSE (its sum
    over k, over K) into res["mse_ch"] (one list of m per iteration), as mfacf computes them."""
    agrees = True
    res.setdefault("mse_ch", [])
    for n, node_mse, node_max in ended:
        it = states.get(n, {})
        if not all(k in it for k in range(1, K + 2)):
            agrees = False
            continue
        errors = [it[k - 1][1][i] - it[k][0][i] for k in range(2, K + 2) for i in range(m)]
        mse, mx = mse_and_max(errors, float(m * K))
        res["mse"].append(mse)
        res["max_abs_e"].append(mx)
        res["mse_ch"].append([mse_and_max(errors[i::m], float(K))[0] for i in range(m)])
        agrees = agrees and mse == node_mse and mx == node_max
    res["node_mse_agrees"] = agrees if ended else None
