"""Which controllers and scenarios a ``puma-eval`` run plays, from its command line's names."""

from __future__ import annotations

import difflib
from collections.abc import Iterable, Sequence
from dataclasses import replace

from train.evaluation.scenarios import DEFAULT_SCENARIOS, SCENARIO_NAMES, SCENARIOS, Scenario
from train.evaluation.specs import (
    BASELINES,
    DEFAULT_RUN_SCENARIOS,
    MODEL_SEPARATOR,
    SHIPPED_POLICIES,
    ControllerSpec,
    UsageError,
    model_spec,
    policy_name,
)
from train.evaluation.user_controllers import is_user_controller, user_spec


def names_of(values: Sequence[str] | None) -> list[str] | None:
    """The names of a ``--controllers`` or ``--scenarios`` option (repeated, or comma-separated)."""
    if values is None:
        return None
    return [n.strip() for v in values for n in v.split(",") if n.strip()]


def _hinted(unknown: Sequence[str], known: Iterable[str], other: Iterable[str], flag: str) -> str:
    """The unknown names, each with the known name it is closest to (a typo), or, when it names the
    other kind of thing, the flag that takes it."""
    kind, known, other = flag.removeprefix("--").removesuffix("s"), list(known), list(other)

    def hint(name: str) -> str:
        if name in other:
            return f"{name} (a {kind}: {flag} {name})"
        close = difflib.get_close_matches(name, known, n=1) or difflib.get_close_matches(name.lower(), known, n=1)
        return f"{name} (did you mean {close[0]}?)" if close else name

    return ", ".join(hint(name) for name in unknown)


def select_controllers(
    names: Sequence[str] | None, shipped: Sequence[ControllerSpec], extra: Sequence[ControllerSpec], has_sb3: bool
) -> tuple[list[ControllerSpec], list[str]]:
    """The controller specs to run and notes to print (skipped learned policies)."""
    available = {n: ControllerSpec(n) for n in BASELINES}
    for spec in [*shipped, *extra]:
        if spec.name in available and available[spec.name].path != spec.path:
            first = available[spec.name].path or "a built-in controller"
            rename = "a learned policy is named after its model's folder: give one a folder of another name"
            if spec.path is not None and policy_name(spec.path) != spec.path.parent.name:  # RUN.best, RUN.sac_N_steps
                rename = (
                    "a run's best model and checkpoints are named after the run's folder: "
                    "give one run a folder of another name"
                )
            raise UsageError(f"two controllers are named {spec.name!r} ({first}, {spec.path}); {rename}")
        available[spec.name] = spec
    if names is None:  # the default run: some controllers only on some scenarios
        only = {n: s for n, s in DEFAULT_RUN_SCENARIOS.items() if n in available}
        chosen = [replace(s, only_scenarios=only[s.name]) if s.name in only else s for s in available.values()]
    else:
        for name in names:
            if is_user_controller(name) and name not in available:
                available[name] = user_spec(name)
            elif MODEL_SEPARATOR in name and name not in available:
                available[name] = model_spec(name, available)
        if not names:
            raise UsageError("--controllers names no controller")
        unknown = [n for n in names if n not in available]
        if unknown:
            listed = _hinted(unknown, available, SCENARIOS, "--scenarios")
            raise UsageError(f"unknown controller(s) {listed}; valid: {', '.join(available)}")
        chosen = [available[n] for n in dict.fromkeys(names)]
        given: dict[str, str] = {}
        for arg, spec in zip(dict.fromkeys(names), chosen, strict=True):
            if given.setdefault(spec.name, arg) != arg:  # two files of one name: one row would hold both
                raise UsageError(
                    f"{given[spec.name]} and {arg} are both scored as {spec.name!r} (a file's controller is "
                    "named FILE:ATTR after the file's name): name it once, or give one file another name"
                )
        for spec in extra:  # --policy models are always run, each once
            if spec not in chosen:
                chosen.append(spec)
    notes = []
    if not has_sb3 and any(s.kind == "learned" for s in chosen):
        skipped = ", ".join(s.name for s in chosen if s.kind == "learned")
        if names is not None or extra:  # asked for by name: not a run without them
            raise UsageError(
                f"the learned policies {skipped} need stable_baselines3, which is not installed "
                "(pip install 'puma-env[rl]')"
            )
        notes.append(
            f"stable_baselines3 is not installed (pip install 'puma-env[rl]'): skipping the learned policies {skipped}"
        )
        chosen = [s for s in chosen if s.kind != "learned"]
    return chosen, notes


def playing(specs: Sequence[ControllerSpec], scenarios: Sequence[Scenario]) -> list[ControllerSpec]:
    """The specs that play at least one of ``scenarios`` (``ControllerSpec.only_scenarios``)."""
    return [s for s in specs if any(s.plays(scenario.base_name) for scenario in scenarios)]


def on_robot_models(specs: Sequence[ControllerSpec], scenarios: Sequence[Scenario]) -> list[ControllerSpec]:
    """The baselines of ``specs`` again on every robot model the scenarios name (``NAME@MODEL``),
    after the last baseline: what a run of the default controllers adds."""
    models = dict.fromkeys(model for scenario in scenarios for model in scenario.robot_models)
    added = [
        ControllerSpec(f"{s.name}{MODEL_SEPARATOR}{m}", only_scenarios=s.only_scenarios)
        for m in models
        for s in specs
        if s.name in BASELINES
    ]
    last = max((k for k, s in enumerate(specs) if s.name in BASELINES), default=-1)
    return [*specs[: last + 1], *added, *specs[last + 1 :]]


def left_out_line(spec: ControllerSpec) -> str:
    """Why a controller of the default set is not in this run: it plays only some scenarios."""
    only = ", ".join(spec.only_scenarios or ())
    return f"left out: {spec.name} (it plays only {only} unless named in --controllers)"


def default_run_controllers(
    specs: Sequence[ControllerSpec], scenarios: Sequence[Scenario]
) -> tuple[list[ControllerSpec], list[str]]:
    """What a run of the default controllers plays on ``scenarios``: ``specs`` and the baselines on
    the scenarios' robot models (``on_robot_models``), less those that play none of them
    (``playing``), and the line that says so for each of those (``left_out_line``)."""
    every = on_robot_models(specs, scenarios)
    kept = playing(every, scenarios)
    return kept, [left_out_line(s) for s in every if s not in kept]


def select_scenarios(names: Sequence[str] | None) -> list[Scenario]:
    if names is None:
        return [SCENARIOS[n] for n in DEFAULT_SCENARIOS]
    if not names:
        raise UsageError("--scenarios names no scenario")
    if "all" in names:  # every scenario, whatever else is named
        return list(SCENARIOS.values())
    unknown = [n for n in names if n not in SCENARIOS]
    if unknown:
        listed = _hinted(unknown, SCENARIO_NAMES, [*BASELINES, *SHIPPED_POLICIES], "--controllers")
        raise UsageError(f"unknown scenario(s) {listed}; valid: {', '.join(SCENARIO_NAMES)}, all")
    return [SCENARIOS[n] for n in dict.fromkeys(names)]
