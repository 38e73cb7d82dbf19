"""The speed table, generated from ``benchmarks/results.json`` (never typed).

``python benchmarks/readme_table.py`` rewrites the block between the markers
``<!-- speed-table -->`` and ``<!-- /speed-table -->`` in the first of ``docs/performance.md`` and
``README.md`` that holds them (:data:`TARGETS`); ``benchmarks/run.py`` calls it after writing
``results.json``, and ``benchmarks/igrf_bench.py`` after updating its row.
"""

from __future__ import annotations

import json
import sys
import tempfile
from pathlib import Path

HERE = Path(__file__).resolve().parent
START, END = "<!-- speed-table -->", "<!-- /speed-table -->"
#: Files that may hold the table, in this order (the speed page first).
TARGETS = (HERE.parent / "docs" / "performance.md", HERE.parent / "README.md")


def _f(v, spec: str = ".3g") -> str:
    return "n/a" if v is None else format(v, spec)


def _command(cmd: str) -> str:
    """A command as a reader would type it (no temporary folders, paths relative to the repository)."""
    words = []
    for w in cmd.split():
        if w.startswith("/tmp/") or w.startswith(tempfile.gettempdir() + "/"):
            w = "DIR"
        elif "/benchmarks/" in w:
            w = "benchmarks/" + w.split("/benchmarks/", 1)[1]
        words.append(w)
    return " ".join(words)


def _reasons(res: dict) -> list[str]:
    """Where a target is not met, what the same run measured about why (numbers from the JSON)."""
    out: list[str] = []
    t = res["targets"]
    b = res["batch"]
    nstep = b["n_traj"] * b["steps_per_trajectory"]
    thr = b["threads"]

    def ns(k: str, cpu: bool = True) -> float:
        return (b["cpu_seconds"] if cpu else b["seconds"])[k] / nstep * 1e9

    for name, v in t.items():
        if v["met"] is not False:
            continue
        if v["ratio"] == "numba-batch/magstab-batch":
            omp, ser = b["seconds"][f"magstab-omp{thr}"], b["seconds"]["magstab-serial"]
            # whether the second thread paid in this run decides which sentence is true
            threads = (f"the {thr}-thread runner took {omp:.3g} s against `magstab-serial` {ser:.3g} s "
                       f"({ser / omp:.2f}x from the threads"
                       if ser / omp > 1.2 else
                       f"no {thr}-thread runner gained from the second thread in wall time: `magstab-omp{thr}` "
                       f"{omp:.3g} s against `magstab-serial` {ser:.3g} s (the cores were taken, load above")
            out.append(
                f"- *Batch*: {threads}; CPU {b['cpu_seconds'][f'magstab-omp{thr}']:.3g} vs "
                f"{b['cpu_seconds']['magstab-serial']:.3g} s; casadi's thread map: {b['seconds'][f'magstab-thread{thr}']:.3g} s). "
                f"What decides is the work per trajectory-step: numba's `prange` kernel {ns(f'numba-prange{thr}'):.0f} CPU ns "
                f"(wall/CPU {ns(f'numba-prange{thr}', False) / ns(f'numba-prange{thr}'):.2f}), its serial kernel "
                f"{ns('numba-serial'):.0f}, magstab's lanes {ns('magstab-serial'):.0f} "
                f"({ns('magstab-serial') / ns(f'numba-prange{thr}'):.2f}x numba's parallel kernel, which does less work "
                "per step than numba's own serial kernel).")
        elif v["ratio"] == "magstab-rk4/numba":
            out.append(f"- *Kernel*: {v['value']:.3g} in wall time, {v['cpu_value']:.3g} in CPU time "
                       f"(`magstab-rk4` {res['cpu_seconds']['magstab-rk4']:.4g} s, `numba` {res['cpu_seconds']['numba']:.4g} s of CPU).")
        elif v["ratio"].endswith("/magstab-simulate"):
            out.append(_whole_process_reason(res["end_to_end"]))
        else:  # a target of an earlier issue: the measurement, its analysis is in benchmarks/README.md
            out.append(f"- *{name}*: {_f(v['value'])} in wall time, {_f(v.get('cpu_value'))} in CPU time "
                       "(see `benchmarks/README.md`).")
    return out


def _whole_process_reason(e: dict) -> str:
    """Why the whole-process target is not met: the CPU budget of the same run against Basilisk's."""
    mg = e["magstab"]
    cpu = e["cpu_seconds"]["magstab-simulate"]
    bsk = e["cpu_seconds"]["basilisk-bcross-cpp"]
    budget = mg.get("cpu_budget_s") or {}
    parts = ", ".join(f"{k.replace('_', ' ')} {v:.2f} s" for k, v in sorted(budget.items(), key=lambda kv: -kv[1]))
    return (f"- *Whole process*: magstab takes {cpu:.3g} s of CPU for the {mg['samples']['integrated']:,} steps "
            f"(by phase, largest first: {parts or 'not recorded in this run'}); Basilisk's all-C++ chain takes "
            f"{bsk:.3g} s of CPU for the same 100 orbits: 10x needs magstab's whole process under {bsk / 10:.2g} s, "
            f"{cpu - bsk / 10:.2g} s less than measured.")


def _igrf_lines(g: dict | None) -> list[str]:
    """The IGRF rows (``igrf`` of results.json, :mod:`igrf_bench`)."""
    if not g:
        return []
    fc = g["first_compile"]["bdot"]
    st, wc = g["step"], g["whole_command"]
    lines = ["", "IGRF-14, degree 13, field and exact dB/dt (`benchmarks/igrf_bench.py`):", "",
             "| target | measured | met |", "|---|---:|---|"]
    for name, t in g["targets"].items():
        lines.append(f"| {name}: {t['target']} | {_f(t['value'])} | {'yes' if t['met'] else 'no'} |")
    e, o = st["end_state"]["cpu_ns_per_step"], st["every_step_outputs"]["cpu_ns_per_step"]
    sz = g.get("series")
    if sz:
        lines += ["", f"The field Function (degree 13, B and dB): {sz['casadi_instructions']:,} casadi operations; its C "
                  f"{sz['casadi_c_bytes'] / 1e3:.0f} kB as casadi expands it, {sz['loop_c_bytes'] / 1e3:.0f} kB as "
                  "magstab generates it (loops over the coefficients)."]
    lines += ["", f"First compile (-Bdot, new process, empty cache): model build {fc['build_s']:.2f} s, first `simulate` "
              f"{fc['first_simulate_s']:.2f} s, of which gcc {fc['gcc_s']:.2f} s for {fc['c_bytes'] / 1e3:.0f} kB of C "
              f"({fc['compiles']} compiles)."
              + (f" First `magstab simulate {g['first_compile']['munin_cli']['scenario']}` (magnet, rods, gravity "
                 f"gradient) into an empty cache: {g['first_compile']['munin_cli']['wall_s']:.3g} s wall, of which gcc "
                 f"{g['first_compile']['munin_cli']['gcc_s']:.2f} s ({g['first_compile']['munin_cli']['compiles']} compiles)."
                 if "munin_cli" in g["first_compile"] else "")
              + f" CPU per RK4 step (1 s, {st['n_steps']:,} steps, best of {st['rounds']}, interleaved"
              + (f"; load average {', '.join(f'{x:.1f}' for x in st['load_average_at_start'])} at the start"
                 if "load_average_at_start" in st else "") + "): "
              f"integration alone dipole {e['dipole']:.0f} ns, IGRF {e['igrf']:.0f} ns; with every step's outputs "
              f"dipole {o['dipole']:.0f} ns, IGRF {o['igrf']:.0f} ns. Whole `magstab simulate`, {wc['orbits']:g} orbits, "
              f"warm: dipole {wc['wall_s']['dipole']:.3g} s ({wc['cpu_s']['dipole']:.3g} s CPU), IGRF "
              f"{wc['wall_s']['igrf']:.3g} s ({wc['cpu_s']['igrf']:.3g} s CPU); IGRF into an empty cache "
              f"{wc['igrf_first_run_empty_cache']['wall_s']:.3g} s."]
    if not g["targets"]["IGRF step within 3x a dipole step (integration alone)"]["met"]:
        ev = st.get("field_evaluation")
        if ev:  # the measured reason: one evaluation's operations and time against the dipole's step
            ns, n_ev, so = ev["cpu_ns_per_evaluation"], ev["evaluations_per_step"], ev["step_operations"]
            rest = e["igrf"] - n_ev * ns
            lines += ["", f"*IGRF step against the dipole's integration alone (not met)*: one field evaluation (B and dB, "
                      f"degree 13) is {ev['loop_operations']['total']:,} floating-point operations in the compiled loops "
                      f"(lane by lane, four lanes a SIMD operation), measured at {ns:.0f} CPU ns; a step makes "
                      f"{n_ev:g} ({so['igrf']['field_calls_per_inlined_block']} calls for {ev['steps_per_inlined_block']} "
                      f"inlined steps, the first of each block answered by the memo), {n_ev * ns:.0f} ns, and its other "
                      f"{so['igrf']['arithmetic']} operations about {rest:.0f} ns, against the dipole's whole step of "
                      f"{so['dipole']['arithmetic']} operations in {e['dipole']:.0f} ns; 3x would need an evaluation in "
                      f"under {max(0.0, 3 * e['dipole'] - rest) / n_ev:.0f} ns, {ns / max(1.0, (3 * e['dipole'] - rest) / n_ev):.1f}x "
                      "less than the series with its exact derivative takes (fewer than 2 evaluations a step would need a "
                      "series fitted in time along the orbit; not built)."]
        else:
            lines += ["", f"*IGRF step against the dipole's integration alone (not met)*: the IGRF step costs "
                      f"{e['igrf'] - e['dipole']:.0f} CPU ns more than the dipole's whole {e['dipole']:.0f} ns step: the "
                      "degree-13 series and its derivative (the operations above, evaluated about twice a step) against "
                      "the dipole's closed form; 3x would need the series in under "
                      f"{max(0.0, 3 * e['dipole'] - e['dipole']):.0f} ns a step."]
    return lines


def _cold_validate_lines(v: dict) -> list[str]:
    """What ``validate --quick`` costs from an empty code cache (job_bench's first run, its compile
    timeline) and after an edit that only invalidates the derivation check's record."""
    c, tl = v["cold"], v["cold"].get("timeline", {})
    tot = tl.get("totals", {})
    la = ", ".join(f"{x:.1f}" for x in c.get("load_average_at_end", v["load_average_at_start"]))
    out = ["", f"From an empty code cache (a private one; load average {la} at its end): {c['wall_s']:.0f} s wall, "
               f"{c['cpu_s']:.0f} s CPU on 2 workers ({c['cpu_s'] / c['wall_s']:.2f} cores), "
               f"{'the same verdicts' if v['same_verdicts'] else 'DIFFERENT verdicts'}. In it: "
               f"{tot.get('compiles', 0)} blocks compiled ({tot.get('distinct_keys', 0)} distinct content keys, "
               f"gcc {tot.get('gcc_s', 0):.0f} s CPU, C generation {tot.get('generate_s', 0):.1f} s, casadi graphs "
               f"{tot.get('graph_build_s', 0):.1f} s, {tot.get('models_built', 0)} models built from sympy in "
               f"{tot.get('model_build_s', 0):.1f} s) and "
               + ("the derivations not regenerated (`symbolic/` matched the record `magstab derive` committed)."
                  if c["derive_check"].get("reused") else
                  f"`derive --check` in {c['derive_check'].get('pieces')} pieces beside the runs "
                  f"({tot.get('derive_s', 0):.0f} s of the pieces' wall time).")]
    if tl.get("same_name"):
        out[-1] += " Blocks of one name compiled under several keys (constants in their C differ): " + "; ".join(
            f"`{n}` {d['keys']} keys, gcc {d['gcc_s']:.1f} s" for n, d in tl["same_name"].items()) + "."
    if "derive_not_reused" in v:
        d = v["derive_not_reused"]
        out[-1] += (f" Warm models with `--rederive` (`derive --check` regenerated, in {d['derive_check'].get('pieces')} "
                    f"pieces beside the runs: what an edit of `symbolic/` costs): {d['wall_s']:.0f} s wall, "
                    f"{d['cpu_s']:.0f} s CPU, {'the same verdicts' if v['same_verdicts'] else 'DIFFERENT verdicts'}.")
    if "target_cold" in v and not v["target_cold"]["met"]:
        out += ["", f"*validate from an empty cache (not met in this run)*: {c['cpu_s']:.0f} s of CPU need at least "
                    f"{c['cpu_s'] / 2:.0f} s on two free cores; the job had {c['cpu_s'] / c['wall_s']:.2f} of them."]
    return out


def _job_lines(j: dict | None, batch: dict | None = None) -> list[str]:
    """The whole-job rows (``jobs`` of results.json, :mod:`job_bench`): validate --quick and the
    10^4-member sweep, each target met or the measured reason it is not; ``batch`` (the batch rows)
    gives the integration's own CPU per trajectory-step."""
    if not j:
        return []
    kernel_ns = None
    if batch and "magstab-serial" in batch.get("cpu_seconds", {}):
        kernel_ns = 1e9 * batch["cpu_seconds"]["magstab-serial"] / (batch["n_traj"] * batch["steps_per_trajectory"])
    lines = ["", "Whole jobs (`benchmarks/job_bench.py`; wall time of a fresh process, CPU of it and its children):", "",
             "| target | measured | met |", "|---|---:|---|"]
    v, sw = j.get("validate"), j.get("sweep")
    if v:
        w2, w1 = v["workers_2"], v["workers_1"]
        lines.append(f"| `magstab validate --quick` <= 120 s on 2 cores, same verdicts: wall, 2 workers | "
                     f"{w2['wall_s']:.0f} s | {'yes' if v['target']['met'] else 'no'} |")
        if "target_cold" in v:
            lines.append(f"| the same from an empty code cache (every model compiled; a fresh clone): wall, 2 workers | "
                         f"{v['cold']['wall_s']:.0f} s | {'yes' if v['target_cold']['met'] else 'no'} |")
    if sw:
        loc, dk = sw["local"], sw["dask"]
        full = sw["members"] >= 10_000
        proj = loc["cpu_s"] * 10_000 / sw["members"] / 2.0  # job_bench.projected_wall_s
        lines.append(f"| 10,000-member sweep of a 10-orbit -Bdot case end to end <= 120 s: `magstab sweep`, "
                     f"2 local processes | " + (f"{loc['wall_s']:.0f} s | {'yes' if loc['wall_s'] <= 120 else 'no'} |" if full else
                     f"not run at 10,000; {sw['members']:,} members took {loc['wall_s']:.0f} s wall, {loc['cpu_s']:.0f} s CPU: "
                     f"{proj:.0f} s projected on 2 free cores | {'no' if proj > 120 else 'not measured'} |"))
        if "dask" in sw["targets"]:
            met = sw["targets"]["dask"]["met"]
            lines.append(f"| the same sweep on a Dask LocalCluster of 2 workers <= 120 s | {dk['wall_s']:.0f} s | "
                         f"{'yes' if met else ('no' if met is False else 'not measured')} |")
        lines.append(f"| the same sweep on a Dask LocalCluster of 2 workers no slower: dask / local | "
                     f"{sw['targets']['dask no slower']['value']:.2f} | {'yes' if sw['targets']['dask no slower']['met'] else 'no'} |")
    if v:
        la = ", ".join(f"{x:.1f}" for x in v["load_average_at_start"])
        lines += ["", f"`validate --quick` (load average {la} at the start): {w2['wall_s']:.0f} s wall, {w2['cpu_s']:.0f} s CPU on "
                  f"2 workers; {w1['wall_s']:.0f} s wall, {w1['cpu_s']:.0f} s CPU on 1 (the serial job); verdicts "
                  f"{'the same, claim by claim' if v['same_verdicts'] else 'DIFFERENT'}: "
                  + ", ".join(f"{k} {n}" for k, n in w2["counts"].items() if n) + "."
                  + (f" Before them, a first run compiled what the code cache lacked (a fresh clone's cost): "
                     f"{v['first_run']['wall_s']:.0f} s wall, {v['first_run']['cpu_s']:.0f} s CPU."
                     if "first_run" in v else "")]
        if "cold" in v:
            lines += _cold_validate_lines(v)
        if not v["target"]["met"]:
            la_end = ", ".join(f"{x:.1f}" for x in v["load_average_at_end"])
            lines += ["", f"*validate (not met in this run)*: the serial job's {w1['wall_s']:.0f} s became {w2['wall_s']:.0f} s on "
                      f"2 workers ({w1['wall_s'] / w2['wall_s']:.2f}x), while the job used {w2['cpu_s']:.0f} s of CPU in "
                      f"{w2['wall_s']:.0f} s: {w2['cpu_s'] / w2['wall_s']:.2f} of the 2 cores, the rest taken by other work "
                      f"(load average {la_end} at the end). On two free cores the pooled job would need at least "
                      f"{w2['cpu_s'] / 2:.0f} s (its CPU over 2 cores), and at least its longest step, the Section 5 "
                      "transients (one process, six runs in turn); this run does not show that it stays under 120 s."]
    if sw:
        la = ", ".join(f"{x:.1f}" for x in sw["load_average_at_start"])
        lines += ["", f"Sweep (load average {la} at the start): {sw['members']:,} members x {loc.get('steps_per_member', 0):,} "
                  f"RK4 steps = {sw['trajectory_steps']:.3g} trajectory-steps; local {loc['wall_s']:.0f} s wall, of which "
                  f"{loc.get('batches_elapsed_s', float('nan')):.0f} s running the batches (the rest: the plan, process "
                  f"start, the table and the summary), {loc['cpu_s']:.0f} s CPU in all; {loc.get('ok', 0):,} of "
                  f"{loc.get('rows', 0):,} runs ok; Dask {dk['wall_s']:.0f} s wall"
                  + (f", {dk['cpu_s'] + dk['cluster_cpu_s']:.0f} s CPU in all (client {dk['cpu_s']:.0f} s, workers, nannies "
                     f"and scheduler {dk['cluster_cpu_s']:.0f} s; workers started with `LEAN_DASK_WORKER_CONFIG`, "
                     f"docs/sweeps.md), {dk.get('ok', 0):,} runs ok. Cores the job had: local "
                     f"{loc['cpu_s'] / loc['wall_s']:.2f}, Dask {(dk['cpu_s'] + dk['cluster_cpu_s']) / dk['wall_s']:.2f} "
                     f"(CPU / wall; the rest went to other work on the shared machine): the wall ratio of one run "
                     f"is as much the machine's load as the path; in CPU, Dask / local = "
                     f"{(dk['cpu_s'] + dk['cluster_cpu_s']) / loc['cpu_s']:.2f}." if "cluster_cpu_s" in dk else ".")]
        if not full or loc["wall_s"] > 120:
            per = 1e9 * loc["cpu_s"] / max(1, sw["trajectory_steps"])
            target_steps = 10_000 * loc.get("steps_per_member", 0)
            lanes = f"{kernel_ns:.0f} CPU ns of the integration alone (`magstab-serial` above)" if kernel_ns else "the integration alone"
            budget = 2e9 * 120 / max(1, target_steps)
            lines += ["", f"*Sweep (not met)*: {per:.0f} CPU ns per trajectory-step in all in this run (integration, "
                      f"judging every logged sample, the plan's validation of every case, process start), against {lanes}; "
                      f"120 s on 2 cores for 10,000 members ({target_steps:.3g} trajectory-steps) allow "
                      f"{budget:.0f} ns. "
                      + (f"The job's {loc['cpu_s']:.0f} s of CPU fit that budget: on two free cores it needs at least "
                         f"{loc['cpu_s'] / 2:.0f} s (its CPU over 2 cores, if nothing waits); it had "
                         f"{loc['cpu_s'] / loc['wall_s']:.2f} of the cores in this run, the rest taken by other work, so "
                         "this run does not show the 120 s." if full and per <= budget else
                         "CPU time under this load is itself inflated (the batch rows above were measured in another "
                         "run); the projection is an estimate, not a measurement.")]
        if not sw["targets"]["dask no slower"]["met"]:
            lines += ["", f"*Dask (not met)*: {dk['wall_s']:.0f} s against {loc['wall_s']:.0f} s local in this run "
                      "(run after the local one, at the load above); distributed's own work beside the batches is "
                      "measured by `benchmarks/dask_overhead.py` (docs/sweeps.md)."]
    return lines


def render(res: dict) -> str:
    """Markdown for one ``results.json``."""
    r, cr, s = res["ratios"], res.get("cpu_ratios", {}), res["seconds"]
    m = res["machine"]
    lines = [
        START,
        f"Measured by `make bench` in one run ({m.get('cores')} cores, load average "
        f"{', '.join(f'{x:.1f}' for x in m.get('load_average_at_start', []))} at the start, "
        f"{', '.join(f'{x:.1f}' for x in m.get('load_average_at_end', []))} at the end; generated from "
        "`benchmarks/results.json` by `benchmarks/readme_table.py`).",
        "",
        "| target (ratio in one run) | measured, wall | CPU time | met |",
        "|---|---:|---:|---|",
    ]
    for name, t in res["targets"].items():
        lines.append(f"| {name}: `{t['ratio']}` {t['target']} | {_f(t['value'])} | {_f(t.get('cpu_value'))} "
                     f"| {'yes' if t['met'] else ('no' if t['met'] is not None else 'n/a')} |")
    e = res.get("end_to_end")
    if e:
        if e.get("separate_run"):
            lines += ["", f"The whole-process rows were measured on their own after that run (`benchmarks/run.py "
                      f"--end-to-end-only`, {e.get('measured', 'date not recorded')}, load average "
                      f"{', '.join(f'{x:.1f}' for x in e.get('load_average_at_start', []))} at the start, "
                      f"{', '.join(f'{x:.1f}' for x in e.get('load_average_at_end', []))} at the end"
                      + ("; Python's bytecode cache on, as for an installed package" if e.get("bytecode_cache") else "")
                      + "); their ratios are from that run."]
        lines += ["", f"Whole processes, {e['orbits']:g} orbits of `{e['scenario']}` (best of {e['rounds']} interleaved rounds):", "",
                  "| command | wall [s] | CPU [s] | vs magstab simulate (wall) |", "|---|---:|---:|---:|"]
        base = e["seconds"]["magstab-simulate"]
        for k, v in e["seconds"].items():
            lines.append(f"| `{_command(e['commands'][k])}` | {v:.3g} | {e['cpu_seconds'][k]:.3g} | {v / base:.3g} |")
        mg = e["magstab"]
        lines += ["", f"magstab's logs: {mg['log_mb']:.1f} MB in all ({', '.join(f'{k} {v:.1f} MB' for k, v in mg['files_mb'].items() if v >= 0.05)}), "
                  f"{mg['samples']['logged']:,} of {mg['samples']['integrated']:,} steps logged; statistics over every step. "
                  f"First run into an empty code cache (the model's one compile): {e['magstab_simulate_first_run_s']:.3g} s."]
        budget = mg.get("cpu_budget_s")
        if budget:
            lines += ["", "CPU-time budget of `magstab simulate` by phase (its best round; `summary.json` `cpu_s`, the rest by difference):", "",
                      "| phase | CPU [s] | share |", "|---|---:|---:|"]
            total = sum(budget.values())
            lines += [f"| {k.replace('_', ' ')} | {v:.3g} | {100 * v / total:.0f} % |" for k, v in budget.items()]
        if "agreement" in e:
            a = e["agreement"]
            sp, ax = a["spin_rate_orbital_mean"], a["max_axis_to_orbit_normal_deg_mean"]
            lines += ["", "Basilisk as an independent engine on the same satellite (-Bdot, window orbits 20..40):", "",
                      "| quantity | magstab | Basilisk 2.12.1 | difference |", "|---|---:|---:|---:|",
                      f"| final spin about the max-inertia axis [ω0] | {sp['magstab']:.4f} | {sp['basilisk']:.4f} | {sp['difference']:+.2g} |",
                      f"| max-inertia axis to orbit normal [deg] | {ax['magstab']:.3f} | {ax['basilisk']:.3f} | {ax['difference']:+.2g} |"]
    b = res["batch"]
    lines += ["", f"Kernel and batch (in-process): `magstab-rk4` {_f(s.get('magstab-rk4'))} s, `numba` {_f(s.get('numba'))} s; "
              f"batch {b['n_traj']} × {b['orbits']:g} orbits on {b['threads']} threads: "
              + ", ".join(f"`{k}` {v:.3g} s" for k, v in b["seconds"].items()) + "."]
    lines += _igrf_lines(res.get("igrf"))
    lines += _job_lines(res.get("jobs"), res.get("batch"))
    reasons = _reasons(res)
    if reasons:
        lines += ["", "Targets not met, and what this run measured about why:", "", *reasons]
    lines.append(END)
    return "\n".join(lines)


def target_file() -> Path:
    """The first of :data:`TARGETS` that holds the markers."""
    for path in TARGETS:
        if path.is_file() and START in (text := path.read_text()) and END in text:
            return path
    raise SystemExit(f"none of {', '.join(str(p) for p in TARGETS)} has a {START} ... {END} block to replace")


def update_readme(results: Path, readme: Path | None = None) -> Path:
    """Replace the marked block of ``readme`` (default :func:`target_file`) with the table of ``results``.

    Returns the file written.
    """
    res = json.loads(Path(results).read_text())
    readme = target_file() if readme is None else Path(readme)
    text = Path(readme).read_text()
    if START not in text or END not in text:
        raise SystemExit(f"{readme}: no {START} ... {END} block to replace")
    a = text.index(START)
    z = text.index(END) + len(END)
    Path(readme).write_text(text[:a] + render(res) + text[z:])
    return readme


if __name__ == "__main__":
    print(f"wrote the speed table into {update_readme(HERE / 'results.json')}")
    sys.exit(0)
