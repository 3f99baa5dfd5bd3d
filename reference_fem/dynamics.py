"""Dynamics: generalized-alpha (Chung and Hulbert 1993) with step control.

Semi-discrete equations (SPEC section 7; the pressure of mixed elements is an
algebraic unknown):

    M a + f_int(u, p) = f_ext,       int (theta(u) - p/k) q dV = 0,

from the straight beam at rest, ``u(0) = 0``, ``v(0) = 0``, and the initial
acceleration from ``M a_0 = f_ext - f_int(0)`` with the supports.  Prescribed
joints (base motion ``r(t) = at + A sin(2 pi f t + phase)``) are Dirichlet
values of ``u`` at every step.

One step ``t_n -> t_{n+1} = t_n + dt`` solves, for ``w_{n+1} = (u, p)_{n+1}``,

    (1/(1-af)) dPi_int(w_af)/dw + int rho a_am . v dV - int rho g . v dV = 0,

    w_af = (1-af) w_{n+1} + af w_n,      a_am = (1-am) a_{n+1} + am a_n,
    a_{n+1} = (u_{n+1} - u_n - dt v_n) / (beta dt^2) - (1 - 2 beta)/(2 beta) a_n,
    v_{n+1} = v_n + dt ((1 - gamma) a_n + gamma a_{n+1}),

with ``am = (2 rho_inf - 1)/(rho_inf + 1)``, ``af = rho_inf/(rho_inf + 1)``,
``gamma = 1/2 - am + af``, ``beta = (1 - am + af)^2 / 4``: second order,
unconditionally stable, high-frequency dissipation set by ``rho_inf``
(``reference.rho_inf``; 1 = none).  Dividing by ``1 - af`` makes the first
term exactly ``f_int(u_af, p_af)`` and the pressure equation
``theta(u_af) = p_af / k``.

Step control (``reference.adaptive``, off by default): the local error of the displacement is
estimated as ``e = dt^2 (beta - 1/6)(a_{n+1} - a_n)`` (Zienkiewicz and Xie
1991) and a step is accepted when the weighted RMS norm
``sqrt(mean(e_i^2)) <= atol + rtol max|u|`` (``analysis.atol``,
``analysis.rtol``; a max-norm reacts to the stiff, physically irrelevant
volumetric vibrations of single nodes and forces micro-steps); the next step is scaled by
``0.9 (tol/err)^(1/3)`` within [0.3, 2].  A step whose Newton solve fails is
halved.  Steps end exactly on the output times ``k * analysis.output_step``.
The first step is ``reference.time_step``; without step control every step
is, except where Newton fails (then it is halved and grows back by 2 per
step).  The fixed step is the default because the error estimate is dominated
by the stiff volumetric vibrations the at-rest start and the base motion's
initial velocity excite, and forces steps of ~1e-5 s that buy nothing at the
tip; the time-step convergence of the reference runs is checked instead by
repeating them with half the step (results/reference/).
"""
from __future__ import annotations

import json
from dataclasses import dataclass, field

import numpy as np
import ufl
from dolfinx import fem
from dolfinx.fem import petsc as fem_petsc
from petsc4py import PETSc

from .formulation import compile_form
from .newton import Newton
from scene.files import write_csv_atomic
from scene.interruption import stopped_message

from .probes import SmallestVolumeRatio
from .scene_checks import RESERVED_SERIES, csv_columns

MIN_STEP = 1e-9


@dataclass
class DynamicResult:
    converged: bool
    message: str
    time_series: dict      # RESERVED_SERIES and one series per probe
    probes: dict           # the probes' series alone
    lines: dict
    statistics: dict = field(default_factory=dict)
    sections: dict = field(default_factory=dict)     # {name: {"times", "values"}} of the scene's sections
    stopped_by: int | None = None                      # the signal that interrupted the march


class DynamicSolver:
    def __init__(self, disc, bcs, load, analysis, reference, prescribe):
        self.disc, self.bcs, self.analysis, self.prescribe = disc, bcs, analysis, prescribe
        self.adaptive = reference["adaptive"]
        rho_inf = reference["rho_inf"]
        self.am = (2 * rho_inf - 1) / (rho_inf + 1)
        self.af = rho_inf / (rho_inf + 1)
        self.gamma = 0.5 - self.am + self.af
        self.beta = 0.25 * (1 - self.am + self.af) ** 2
        self.dt0 = reference["time_step"]
        W, w = disc.W, disc.w
        self.w_n, self.v_n, self.a_n = fem.Function(W), fem.Function(W), fem.Function(W)
        self.dt = fem.Constant(disc.mesh, PETSc.ScalarType(self.dt0))
        u, p = disc.split(w)
        u_n, p_n = disc.split(self.w_n)
        v_n, _ = disc.split(self.v_n)
        a_n, _ = disc.split(self.a_n)
        dt, beta, am, af = self.dt, self.beta, self.am, self.af
        a_new = (u - u_n - dt * v_n) / (beta * dt ** 2) - (1 - 2 * beta) / (2 * beta) * a_n
        a_m = (1 - am) * a_new + am * a_n
        u_af = (1 - af) * u + af * u_n
        p_af = (1 - af) * p + af * p_n if disc.mixed else None
        test = ufl.TestFunction(W)
        v = ufl.TestFunctions(W)[0] if disc.mixed else test
        rho = disc.material.density
        internal = (1 / (1 - af)) * ufl.derivative(disc.energy_density_of(u_af, p_af) * disc.dx, w, test)
        residual = internal + rho * ufl.dot(a_m, v) * disc.dx - disc.load_work(v, load)
        self.newton = Newton(disc, residual, bcs, tolerance=analysis["tolerance"],
                             max_iterations=analysis["max_iterations"])
        f = compile_form(disc.load_work(v, load))
        vec = fem_petsc.assemble_vector(f)
        vec.ghostUpdate(addv=PETSc.InsertMode.ADD, mode=PETSc.ScatterMode.REVERSE)
        fem_petsc.set_bc(vec, bcs, scale=0.0)
        u_owned = self.newton.u_owned
        self.f_scale = float(np.sqrt(disc.mesh.comm.allreduce(float(np.sum(vec.array_r[u_owned] ** 2)))))
        self._initial_acceleration(load)
        self.smallest_J = SmallestVolumeRatio(disc)

    def _initial_acceleration(self, load):
        """``M a_0 = f_ext`` with zero acceleration on the supports.

        Posed on the mixed space itself, with a pressure mass matrix on the
        pressure block (whose right-hand side is zero, so its solution is
        zero): dolfinx 0.5 assembles forms on a collapsed subspace wrongly in
        parallel (column indices of the parent space; seen as memory
        corruption under ``mpirun``), so no form here lives on one."""
        disc = self.disc
        rho = disc.material.density
        if disc.mixed:
            (a, p), (v, q) = ufl.TrialFunctions(disc.W), ufl.TestFunctions(disc.W)
            mass = rho * ufl.inner(a, v) * disc.dx + p * q * disc.dx
        else:
            a, v = ufl.TrialFunction(disc.W), ufl.TestFunction(disc.W)
            mass = rho * ufl.inner(a, v) * disc.dx
        M = fem_petsc.assemble_matrix(compile_form(mass), bcs=self.bcs)   # rows and columns of the supports: identity
        M.assemble()
        b = fem_petsc.assemble_vector(compile_form(disc.load_work(v, load)))
        b.ghostUpdate(addv=PETSc.InsertMode.ADD, mode=PETSc.ScatterMode.REVERSE)
        fem_petsc.set_bc(b, self.bcs, scale=0.0)                          # zero acceleration there
        ksp = PETSc.KSP().create(disc.mesh.comm)
        ksp.setType("preonly")
        ksp.getPC().setType("cholesky")
        ksp.getPC().setFactorSolverType("mumps")
        ksp.setOperators(M)
        ksp.solve(b, self.a_n.vector)
        self.a_n.x.scatter_forward()
        ksp.destroy()
        M.destroy()
        b.destroy()

    # -- one step --------------------------------------------------------------
    def _kinematics(self, dt):
        """``a_{n+1}``, ``v_{n+1}`` from the solved ``u_{n+1}`` (arrays on all W dofs)."""
        u, u_n = self.disc.w.x.array, self.w_n.x.array
        v_n, a_n = self.v_n.x.array, self.a_n.x.array
        beta, gamma = self.beta, self.gamma
        a = (u - u_n - dt * v_n) / (beta * dt ** 2) - (1 - 2 * beta) / (2 * beta) * a_n
        v = v_n + dt * ((1 - gamma) * a_n + gamma * a)
        return a, v

    def _error(self, a_new):
        """Weighted RMS of the local error estimate over the displacement dofs."""
        disc, comm = self.disc, self.disc.mesh.comm
        dofs = self.newton.u_owned
        e = self.dt.value ** 2 * abs(self.beta - 1 / 6) * (a_new[dofs] - self.a_n.x.array[dofs])
        from mpi4py import MPI
        u_max = comm.allreduce(float(np.max(np.abs(disc.w.x.array[dofs]), initial=0.0)), op=MPI.MAX)
        weight = self.analysis["atol"] + self.analysis["rtol"] * u_max
        total = comm.allreduce(float(np.sum((e / weight) ** 2)))
        count = comm.allreduce(len(dofs))
        return float(np.sqrt(total / max(count, 1)))

    def solve(self, probes, fields=None, progress=None, long_run=None) -> DynamicResult:
        """March to ``analysis.end_time``; ``progress``: a :func:`scene.progress.bar` over the simulated time.

        ``long_run`` (:class:`scene.checkpoint.LongRun`): after each accepted step the ranks
        agree whether a signal asked them to stop and whether a checkpoint is due; the
        checkpoint gathers every rank's w_n, v_n, a_n (its local dofs, ghosts included) to
        rank 0, which writes one file with the series so far (:meth:`_state`); with
        ``long_run.resume`` the march continues from it, on the same number of ranks."""
        an, disc = self.analysis, self.disc
        end, out_step = an["end_time"], an["output_step"]
        n_out = int(round(end / out_step))
        out_times = [min(k * out_step, end) for k in range(n_out + 1)]
        if out_times[-1] < end - 1e-12:
            out_times.append(end)
        line_times = {ln["name"]: sorted(ln["times"] or [end]) for ln in probes.lines}
        section_times = {sec["name"]: sorted(sec["times"] or [end]) for sec in probes.sections}
        timed = {**line_times, **section_times}          # names are unique over probes, lines and sections
        series = {name: [] for name in RESERVED_SERIES}
        probe_series = {p["name"]: [] for p in probes.probes}
        lines = {name: {"s": None, "times": [], "values": []} for name in line_times}
        sections = {name: {"times": [], "values": []} for name in section_times}
        stats = {"steps": 0, "rejected_steps": 0, "newton_iterations": 0, "min_step": np.inf, "max_step": 0.0,
                 "rejections": []}     # [t, dt, why] of every rejected step

        def record(t):
            due = {name for name, times in timed.items() if any(abs(t - s) < 1e-9 for s in times)}
            values = probes.evaluate(due)       # the lines and sections of other times are not computed
            series["t"].append(t)
            series["tip_displacement"].append(values["tip"])
            min_J, where = self.smallest_J()
            series["min_J"].append(min_J)
            series["min_J_at"].append(where)
            for name, value in values["probes"].items():
                probe_series[name].append(value)
            for name in line_times:
                if name in due:
                    lines[name]["s"] = values["lines"][name]["s"]
                    lines[name]["times"].append(t)
                    lines[name]["values"].append(values["lines"][name]["values"])
            for name in section_times:
                if name in due:
                    sections[name]["times"].append(t)
                    sections[name]["values"].append(values["sections"][name])
            if fields:
                fields.write(t)

        # the line probes may ask for times between output times: stop there too
        stops = sorted(set(out_times[1:]) | {s for ts in timed.values() for s in ts if 0 < s <= end})
        resume = getattr(long_run, "resume", None)
        if resume is None:
            # the at-rest start; joints sit at r(0)
            self.prescribe(0.0)
            fem.set_bc(disc.w.x.array, self.bcs)
            disc.w.x.scatter_forward()
            self.w_n.x.array[:] = disc.w.x.array
            record(0.0)
            t, dt, message, stop_index = 0.0, self.dt0, "", 0
        else:
            t, dt, message, stop_index = self._restore(resume, series, probe_series, lines, sections, stats, fields)
        stopped = None

        def state():
            return self._state(t, dt, message, stop_index, series, probe_series, lines, sections, stats, fields)
        while stop_index < len(stops):
            target = stops[stop_index]
            dt = min(dt, target - t, an["output_step"])
            last = target - (t + dt) < MIN_STEP
            if last:
                dt = target - t
            self.dt.value = dt
            self.prescribe(t + dt)
            # predictor: constant acceleration
            disc.w.x.array[:] = self.w_n.x.array + dt * self.v_n.x.array + 0.5 * dt ** 2 * self.a_n.x.array
            outcome = self.newton.solve(self.f_scale)
            stats["newton_iterations"] += outcome.iterations
            if outcome.converged:
                a_new, v_new = self._kinematics(dt)
                err = self._error(a_new) if self.adaptive else 0.0
                if err <= 1.0:
                    t += dt
                    stats["steps"] += 1
                    stats["min_step"] = min(stats["min_step"], dt)
                    stats["max_step"] = max(stats["max_step"], dt)
                    self.a_n.x.array[:] = a_new
                    self.v_n.x.array[:] = v_new
                    self.w_n.x.array[:] = disc.w.x.array
                    if last:
                        if any(abs(t - s) < 1e-9 for s in out_times) or any(
                                abs(t - s) < 1e-9 for ts in timed.values() for s in ts):
                            record(t)
                        stop_index += 1
                        t = target
                    if progress:
                        progress.update_to(t, steps=stats["steps"], newton=stats["newton_iterations"])
                    if self.adaptive:
                        dt = dt * min(2.0, max(0.3, 0.9 * max(err, 1e-10) ** (-1 / 3)))
                    else:
                        dt = min(2 * dt, self.dt0)
                    if long_run is not None and long_run.after_step(t, state):
                        stopped = long_run.stopped_by
                        break
                    continue
                stats["rejected_steps"] += 1
                stats["rejections"].append([t, dt, f"error estimate {err:.3g} > 1"])
                dt *= max(0.3, 0.9 * err ** (-1 / 3))
            else:
                stats["rejected_steps"] += 1
                message = outcome.message
                stats["rejections"].append([t, dt, message])
                dt /= 2
            disc.w.x.array[:] = self.w_n.x.array
            if dt < MIN_STEP:
                message = f"time step below {MIN_STEP:g} s at t = {t:.6g} s: {message}"
                break
        converged = stop_index == len(stops)
        if stopped is not None:
            message = stopped_message(stopped, t, dynamic=True)
        stats["min_step"] = stats["min_step"] if stats["steps"] else None
        stats["end_time_reached"] = t
        return DynamicResult(converged, "" if converged else message, {**series, **probe_series},
                             probe_series, lines, stats, sections, stopped)

    # -- checkpoints ----------------------------------------------------------
    def _state(self, t, dt, message, stop_index, series, probe_series, lines, sections, stats, fields):
        """The march's state on rank 0 (None on the others), every rank's arrays gathered."""
        mine = {"w_n": self.w_n.x.array.copy(), "v_n": self.v_n.x.array.copy(), "a_n": self.a_n.x.array.copy()}
        gathered = self.disc.mesh.comm.gather(mine, root=0)
        if gathered is None:
            return None
        tables = {"series": series, "probe_series": probe_series, "lines": lines, "sections": sections,
                  "stats": stats, "fields": None if fields is None else fields.entries}
        return {"t": t, "dt": dt, "message": message, "stop_index": stop_index,
                "ranks": {str(rank): arrays for rank, arrays in enumerate(gathered)},
                "tables": json.dumps(tables, default=_plain)}

    def _restore(self, state, series, probe_series, lines, sections, stats, fields):
        """Put a checkpoint's state (:meth:`_state`) back on this rank; (t, dt, message, stop_index)."""
        mine = state["ranks"][str(self.disc.mesh.comm.rank)]
        for name, function in (("w_n", self.w_n), ("v_n", self.v_n), ("a_n", self.a_n)):
            function.x.array[:] = mine[name]
        self.disc.w.x.array[:] = mine["w_n"]
        tables = json.loads(state["tables"])
        for mine_table, name in ((series, "series"), (probe_series, "probe_series"), (lines, "lines"),
                                 (sections, "sections"), (stats, "stats")):
            mine_table.clear()
            mine_table.update(tables[name])
        if fields is not None and tables["fields"] is not None:
            fields.entries = [tuple(entry) for entry in tables["fields"]]
        return state["t"], state["dt"], state["message"], state["stop_index"]


def _plain(value):
    """JSON of what the series hold besides floats and lists (numpy arrays and scalars)."""
    if hasattr(value, "tolist"):
        return value.tolist()
    raise TypeError(f"a {type(value).__name__} in a checkpoint's series")


def write_time_series(path, series) -> None:
    """CSV: ``t, tip_dx, tip_dy, tip_dz`` (m), ``min_J, min_J_at_x, _y, _z`` and one column (or
    ``NAME_x, _y, _z``, or ``NAME_xx, _xy, ..., _zz`` of a stress) per probe."""
    header, columns = ["t"], [series["t"]]
    for name, values in series.items():
        if name == "t":
            continue
        values = np.asarray(values, dtype=float)
        header += csv_columns(name, values.ndim == 2, tensor=values.ndim == 3)
        columns += list(values.reshape(len(values), -1).T) if values.ndim > 1 else [values]
    write_csv_atomic(path, header, [list(row) for row in zip(*columns)])
