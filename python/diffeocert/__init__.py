"""diffeocert: prove that a learned BiLipNet motion planner is safe, or get the counterexample.

    import diffeocert
    model = diffeocert.load_model("corridor.safetensors")
    g, J = model.eval(points)              # points (N, 2) in model coordinates
    x = model.inverse(z)                   # g^{-1}(z)
    cert = diffeocert.certify(model, property="corridor.property.yaml")
    cert["verdict"]                        # "certified" | "violated" | "inconclusive"
    plan = diffeocert.plan(certificate="cert.json", start=(-6, 6), goal=(3, -1))
    plan["safe_by"]                        # "certificate": every trajectory safe by Thm 1

    # From a Flax checkpoint (pure numpy, no jax needed here):
    diffeocert.export_flax(restored, "model.safetensors",
                           normalization={"scale": 1 / 16, "offset": 0.5}, goal=(0, 6))

The certificate is the same JSON object as `diffeocert certify --json`
(schema diffeocert.certificate/1, docs/certificate-schema.md), as a dict.
Errors from the library raise diffeocert.Error, whose exit_code is the CLI's
(65 bad data, 66 missing file, 64 bad usage); an option out of range raises
diffeocert.InvalidOptions, both a ValueError and an Error (exit_code 64).
"""

import os as _os

from ._diffeocert import Error, InvalidOptions, Model, __version__, load_model, render_html, render_junit, render_markdown
from ._diffeocert import certify as _certify
from ._diffeocert import plan as _plan
from ._diffeocert import train as _train
from .flax_export import export_flax, flatten_params, normalization_from_range, write_safetensors

__all__ = [
    "Error", "InvalidOptions", "Model", "__version__", "load_model", "certify", "plan", "train", "render_html", "render_junit",
    "render_markdown", "export_flax", "flatten_params", "normalization_from_range", "write_safetensors",
]


def _path(p):
    return None if p is None else _os.fspath(p)


def certify(model, property=None, *, safe_set=None, center_point=None, center=None, radius=None,
            normalization=None, input_scale=None, input_offset=None, lambda_=None, method=None, tolerance=None,
            data=None, goals=None, units=None, min_coverage=None, max_velocity=None, max_kappa=None,
            min_sigma=None, threads=0, search=True, coverage=True, local_bounds=True, figures=None,
            json=None, html=None, junit=None, markdown=None, figures_dir=None, progress=None):
    """Certify `model` (a Model or a path) and return the certificate as a dict.

    property:      a property file (.yaml / .json); keyword arguments override it
    safe_set:      a path, inline WKT or GeoJSON text, a GeoJSON dict, or "corridor"
    center_point:  world point whose image is the ball's centre (or center=: z-space)
    radius:        a number, or "max" (default): the largest provable radius
    normalization: {"scale": s, "offset": o} (x_model = s * x_world + o), or
                   input_scale= / input_offset=; default: the property, else the
                   model's metadata, else the corridor scenario's
    lambda_:       the planner rate; min_coverage, max_velocity, max_kappa, min_sigma: gates
    json, html, junit, markdown, figures_dir: also write those reports (like the CLI)
    figures:       keep the figures' data in the certificate; default: only when
                   html= or figures_dir= draws them (the data costs more than the proof)
    progress:      called with a dict per coarse step of the engines (stage, done,
                   total, the stage's current lower_bound / upper_bound and bound_name);
                   an exception it raises stops nothing but is raised when the job ends
    The GIL is released while the proof runs.
    """
    if normalization is not None:
        if input_scale is not None or input_offset is not None:
            raise ValueError("give normalization= or input_scale=/input_offset=, not both")
        input_scale, input_offset = normalization["scale"], normalization["offset"]
    if not isinstance(model, Model):
        model = _os.fspath(model)
    if safe_set is not None and not isinstance(safe_set, (str, dict)):
        safe_set = _os.fspath(safe_set)
    return _certify(model, _path(property), safe_set, center_point, center, radius, input_scale, input_offset,
                    lambda_, method, tolerance, _path(data), goals, units, min_coverage, max_velocity, max_kappa,
                    min_sigma, threads, search, coverage, local_bounds, figures, _path(json) or "",
                    _path(html) or "", _path(junit) or "", _path(markdown) or "", _path(figures_dir) or "",
                    progress)


def plan(certificate=None, *, model=None, scenario=None, safe_set=None, start=None, goal=None, starts=None,
         goals=None, goal_path=None, center=None, radius=None, flow="natural-gradient", lambda_=None, t_final=None,
         samples=None, arrival_tolerance=None, goal_speed_bound=0.0, closed_loop=False, skip_outside=False,
         compare_gradient_flow=False, cold_inverse=False, normalization=None, input_scale=None, input_offset=None,
         reproducible=False, threads=0, json=None, csv=None, svg=None, speed_limit=None, on_note=None):
    """Plan trajectories x(t) = g^{-1}(z(t)) as `diffeocert plan` does; returns the plan as a dict
    (the same JSON as `diffeocert plan --json`, schema diffeocert.plan/1).

    certificate:   a certified certificate (path): model, normalisation and X' from it, every start
                   and goal proved in X' (skip_outside: drop those outside instead of raising)
    model:         without a certificate, a Model or a path (or "shear"); scenario="corridor" /
                   safe_set= to check the samples against, center= / radius= for X'
    start, goal:   points (x, y) in world units; starts=, goals=: files of points (every pair)
    goal_path:     a moving goal (Thm 2), CSV t,x,y
    lambda_, t_final, samples, arrival_tolerance, flow: as the CLI's flags (defaults: the certificate's
                   lambda, t_final 10 / lambda)
    json, csv, svg: also write those files (like the CLI)
    speed_limit:   the robot's top speed V (world units/s): the same paths re-timed on the flow scaled
                   by min(1, V / |f|), as --speed-limit (with a certificate, lambda 1 unless lambda_=)
    on_note:       optional callable, called with each note (a default taken, a start skipped)
    Errors raise diffeocert.Error with the CLI's exit code; a plan with samples outside the safe set
    is returned with "safe_by": "violated". The GIL is released while it plans.
    """
    if normalization is not None:
        if input_scale is not None or input_offset is not None:
            raise ValueError("give normalization= or input_scale=/input_offset=, not both")
        input_scale, input_offset = normalization["scale"], normalization["offset"]
    if model is not None and not isinstance(model, Model):
        model = _os.fspath(model)
    return _plan(certificate=_path(certificate), model=model, scenario=scenario, safe_set=_path(safe_set),
                 start=start, goal=goal, starts=_path(starts), goals=_path(goals), goal_path=_path(goal_path),
                 center=center, radius=radius, flow=flow, lambda_=lambda_, t_final=t_final, samples=samples,
                 arrival_tolerance=arrival_tolerance, goal_speed_bound=goal_speed_bound, closed_loop=closed_loop,
                 skip_outside=skip_outside, compare_gradient_flow=compare_gradient_flow, cold_inverse=cold_inverse,
                 input_scale=input_scale, input_offset=input_offset, reproducible=reproducible, threads=threads,
                 json=_path(json) or "", csv=_path(csv) or "", svg=_path(svg) or "", speed_limit=speed_limit,
                 on_note=on_note)


def train(config=None, out="model.safetensors", *, safe_set=None, goal=None, robot_radius=None, sphere_world=False,
          data=None, epochs=None, seed=None, threads=None, log=None, report=None, progress=None):
    """Train a BiLipNet and return the model's path: `diffeocert train` as one call (the same job,
    api/train_job.h, so the same arguments give the same model as the CLI).

    config: a training configuration (dict, or a path to its JSON; see models/corridor.train.json),
            None for the shipped corridor recipe, or with safe_set the own-map recipe (the map's own
            coordinates; goal required), as `train --safe-set MAP --goal X,Y`
    goal: (x, y) in world units (overrides the configuration's goal_world)
    robot_radius, sphere_world: as --robot-radius, --sphere-world
    report: a path to write the planner report to (as --report; None: no report, --no-report)
    progress: optional callable, called with a dict per logged epoch
    The training log goes to `log` (default: out + ".log.jsonl").
    """
    if config is not None and not isinstance(config, dict):
        config = _os.fspath(config)
    if goal is not None:
        goal = "%r,%r" % (float(goal[0]), float(goal[1]))
    return _train(config, _os.fspath(out), _path(safe_set), goal, robot_radius, bool(sphere_world), _path(data),
                  epochs, seed, threads, _path(log), _path(report), progress)
