"""The navigation section of the reproduction report (issue 11): per-lap tracking MSE and max
|e| per axis for both laws, minimum clearance of the driven trajectory, lap time, status.

`build_nav_section(results)` takes the combined metrics of `python -m sil navigate`
(sil.navigate.run_experiment's dict: {'scenario', 'method', 'status', 'laws': {law: metrics}},
optionally 'plots': [file names]) and returns Markdown lines. A lap that collided or ended in
the safety stop is shown as a failure, never hidden."""
from typing import List, Optional

SHOW_LAPS = (1, 5, 10)


def _f(v, spec=".4g") -> str:
    return "-" if v is None else format(v, spec)


def _controller_text(results: dict) -> str:
    """What drives the axes: section 1's two channels, or the SPEC 6 controller of the run."""
    fam = (results.get("config") or {}).get("controller")
    if not fam:
        return "two ILC-MFAC channels (x, y)"
    q = f", ILC Q-filter q = {fam['q']:g}" if fam.get("q") else ""
    if fam["form"] == "mimo" and fam.get("m") == 2:
        return f"one 2 x 2 MIMO CFDL ILC-MFAC controller (inputs u_x, u_y; SPEC 6.5{q})"
    if fam["form"] == "mimo":
        return f"two 1 x 1 MIMO CFDL ILC-MFAC controllers (x, y; SPEC 6.5{q})"
    return f"two {fam['form']} ILC-MFAC channels (x, y; SPEC 6{q})"


def learning_ratio(mse: List[Optional[float]], n: int = 10) -> Optional[float]:
    """MSE of lap n over lap 1 (None when either is missing or lap 1 is 0)."""
    if len(mse) < n or mse[0] in (None, 0) or mse[n - 1] is None:
        return None
    return mse[n - 1] / mse[0]


def verdict(r: dict) -> str:
    """'learns' when laps 10 of both axes are at most a tenth of lap 1 and the run is done;
    'FAILED: <status>' for a collision or a stop; 'does not learn enough' otherwise."""
    if r.get("status") != "done":
        return f"FAILED: {r.get('status')}"
    ratios = [learning_ratio(r.get("mse_x", [])), learning_ratio(r.get("mse_y", []))]
    if any(q is None for q in ratios):
        return "not enough laps"
    return "learns" if all(q <= 0.1 for q in ratios) else "does not learn enough"


def build_nav_section(results: dict) -> List[str]:
    """Markdown lines of the navigation section (see the module text)."""
    laws = results.get("laws", {})
    lines = ["## Navigation: IAPF path planning + ILC-MFAC trajectory tracking", ""]
    if not laws:
        return lines + ["The navigation run did not produce results.", ""]
    any_r = next(iter(laws.values()))
    plan = any_r.get("plan", {})
    lines.append(f"Scenario **{results.get('scenario')}**, planner {results.get('method')}: plan "
                 f"{plan.get('status')}, length {_f(plan.get('length'))}, min distance "
                 f"{_f(plan.get('min_dist'))}, {plan.get('iterations')} iterations. The node plans "
                 "against the plant's map (sensing queries; the robot does not move), resamples "
                 f"the path into K = {any_r.get('K')} steps per axis and drives it over "
                 f"{any_r.get('laps_requested')} laps with {_controller_text(results)} on the "
                 "mecanum plant (sil/plants/mecanum.py: dead zone, saturation, Coulomb + viscous "
                 "friction, axis coupling, payload change). Safety margin "
                 f"{_f(any_r.get('margin'))} m; lap time {_f(any_r.get('lap_time_s'))} s (simulated)."
                 + (" Node and plant over CAN FD frames on vcan (sil/plants/mecanum_can.py)."
                    if results.get("transport") == "can" else ""))
    lines += ["", "| law | status | laps | lap | MSE x | MSE y | max abs e x | max abs e y | "
              "min clearance | verdict |", "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |"]
    for law, r in laws.items():
        rows = r.get("laps", [])
        show = [row for row in rows if row["lap"] in SHOW_LAPS]
        if rows and rows[-1] not in show:
            show.append(rows[-1])
        first = True
        for row in show:
            mse = row.get("mse") or [None, None]
            mx = row.get("max_abs_e") or [None, None]
            head = (f"| {law} | {r['status']} | {r['laps_done']}/{r['laps_requested']} "
                    if first else "| | | ")
            tail = f"| {verdict(r)} |" if first else "| |"
            st = "" if row["status"] == "ok" else f" ({row['status'].upper()})"
            lines.append(f"{head}| {row['lap']}{st} | {_f(mse[0])} | {_f(mse[1])} | {_f(mx[0])} | "
                         f"{_f(mx[1])} | {_f(row.get('min_clearance'))} {tail}")
            first = False
    lines += ["", "| law | MSE lap 10 / lap 1 (x, y) | min clearance of the driven trajectory | "
              "collision laps | safety stop | node MSE = log MSE | wall time |",
              "| --- | --- | --- | --- | --- | --- | --- |"]
    for law, r in laws.items():
        qx, qy = learning_ratio(r.get("mse_x", [])), learning_ratio(r.get("mse_y", []))
        coll = r.get("collision_laps") or []
        lines.append(f"| {law} | {_f(qx, '.3g')}, {_f(qy, '.3g')} | {_f(r.get('min_clearance'))} | "
                     f"{', '.join(map(str, coll)) if coll else 'none'} | "
                     f"{'YES' if r.get('safety_stop') else 'no'} | {r.get('node_mse_agrees')} | "
                     f"{_f(r.get('wall_time_s'), '.1f')} s |")
    failed = [law for law, r in laws.items() if r.get("status") != "done"]
    if failed:
        lines += ["", f"**Failure**: {', '.join(failed)} did not complete every lap safely "
                  "(a collision or a safety stop is a failure)."]
    if results.get("plots"):
        lines += [""] + [f"![{p}]({p})" for p in results["plots"]]
    lines.append("")
    return lines
