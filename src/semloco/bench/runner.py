"""Run a benchmark's independent runs: serially or in parallel, locally or on Ray, resumably.

Every benchmark run is a picklable spec (a frozen dataclass whose ``slug`` names the run) handed
to a module-level function that returns a JSON-able dict or a result record
(`semloco.bench.results`, stored as its ``to_json()``). `run_all` runs the specs that have
no stored result yet, each in a fresh reproducible process (`semloco.bench.procs`) or as a
Ray task, stores every result as soon as it arrives (``run_dir/<slug>.json``, written
atomically), and returns the results in the order of the specs. An interrupted benchmark
therefore loses at most the runs that were in flight, and the numbers do not depend on the
worker count or on where a run ran.

Every failure record an env keeps during a run (`semloco.envs.forensics`) is stored beside
it, ``run_dir/<slug>.failures.npz`` (`semloco.sim.forensics.save_records`), with no help from
the run's function (`KeepRecords`); a function may also return its result with files of its
own (`Stored`). The files are written before the result, whose stored JSON names them
(``"files"``), and a run walked again drops the old ones (`ATTACHMENT_SUFFIXES`).

A stored result is reused only if it was produced for the same spec, extra arguments and
failure rule (kept beside it as its ``key``); anything else in ``run_dir`` is run again. A
spec's settings dataclass (the walking benchmarks' `ControllerConfig`, `controller_for_runs`)
is keyed by its `semloco.config.settings_digest`, so a changed MPC horizon or gain walks the
run again. `run_specs` is the benchmarks' common skeleton around `run_all`: typed results and
the wall time they took.
"""

from __future__ import annotations

import json
import time
from collections.abc import Callable, Sequence
from concurrent.futures import as_completed
from dataclasses import dataclass, fields, is_dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any, Generic, TypeVar

from semloco.bench.records import JsonRecord
from semloco.bench.report import stamped
from semloco.config import KEYED_OFF_DEFAULT as KEYED_OFF_DEFAULT  # re-exported for run specs
from semloco.config import settings_digest, unkeyed

if TYPE_CHECKING:
    from semloco.control import ControllerConfig

R = TypeVar("R", bound=JsonRecord)

FORMAT = "semloco-run-v1"

FAILURE_RECORDS_SUFFIX = ".failures.npz"
"""A run's failure records, beside its JSON (`semloco.sim.forensics.save_records`)."""
ATTACHMENT_SUFFIXES = (FAILURE_RECORDS_SUFFIX,)
"""The files a run may keep beside its JSON: a stored run walked again loses the old ones."""


@dataclass(frozen=True)
class Stored:
    """A run's result and the files to store beside it (``files``: suffix → bytes, written at
    ``run_dir/<slug><suffix>``; without a ``run_dir`` they are dropped)."""

    result: Any
    files: dict[str, bytes]


@dataclass(frozen=True)
class KeepRecords:
    """``fn`` run with the failure records its envs keep collected (`semloco.envs.forensics`):
    its result, as a `Stored` with the records' file where there are any. Picklable like ``fn``."""

    fn: Callable[..., Any]

    def __call__(self, spec: Any, *args: Any) -> Any:
        from semloco.envs.forensics import collected_records
        from semloco.sim.forensics import records_bytes

        with collected_records() as records:
            result = self.fn(spec, *args)
        if not records or isinstance(result, Stored):
            return result
        return Stored(result, {FAILURE_RECORDS_SUFFIX: records_bytes(records)})


def controller_for_runs(config: ControllerConfig | None = None) -> ControllerConfig:
    """The controller settings a benchmark's env walks with: ``config``, or for None what the
    env builds then (the defaults at its default control period). A run's key digests these,
    so changed defaults walk stored runs again too."""
    from semloco.control import ControllerConfig
    from semloco.envs.config import EnvTiming

    return config if config is not None else ControllerConfig(control_dt_s=EnvTiming().control_dt_s)


NOT_KEYED = "not_keyed"
"""Metadata flag of a run spec's field that its stored key leaves out (a policy object handed in
from Python: it is keyed by its name and digest, fields that are keyed)."""


def spec_fields(spec: Any) -> dict[str, Any]:
    """A run spec's fields as its stored key holds them: a nested settings dataclass by its
    `semloco.config.settings_digest`, every other value as it is; fields marked `NOT_KEYED`
    left out, and those `semloco.config.unkeyed` leaves out (`KEYED_OFF_DEFAULT` at its default)."""
    out = {}
    for f in fields(spec):
        if f.metadata.get(NOT_KEYED):
            continue
        value = getattr(spec, f.name)
        if unkeyed(f, value):
            continue
        out[f.name] = settings_digest(value) if is_dataclass(value) else value
    return out


def run_key(spec: Any, args: Sequence[Any]) -> dict:
    """What a stored result must have been computed from to be reused: the spec
    (`spec_fields`), the extra arguments and the env's failure rule (runs stored before the
    rule was keyed lack it)."""
    from semloco.envs.config import EnvConfig

    return {
        "format": FORMAT,
        "spec": spec_fields(spec) if is_dataclass(spec) else repr(spec),
        "args": json.loads(json.dumps(list(args), default=str)),
        "failure_rule": EnvConfig().failure_rule(),
    }


def load_stored(path: Path, key: dict) -> dict | None:
    """The result stored at ``path`` if it was computed for ``key``, else None."""
    try:
        stored = json.loads(path.read_text())
    except (OSError, ValueError):
        return None  # missing, or cut short by a crash: run it again
    if not isinstance(stored, dict) or stored.get("key") != key:
        return None
    return stored.get("result")


def store(path: Path, key: dict, result: dict | JsonRecord, files: dict[str, bytes] | None = None) -> None:
    """Store ``result`` (a record as its ``to_json()``) at ``path`` with its ``key`` and the
    version that computed it (`semloco.bench.report.stamped`), atomically; ``files`` (suffix →
    bytes) first, beside it (``NAME<suffix>`` for ``path`` ``NAME.json``), named in the JSON's
    ``"files"``. Files of `ATTACHMENT_SUFFIXES` not given are removed (another walk's)."""
    data = result.to_json() if isinstance(result, JsonRecord) else result
    path.parent.mkdir(parents=True, exist_ok=True)
    files = files or {}
    stem = path.name[: -len(".json")] if path.name.endswith(".json") else path.name
    for suffix in ATTACHMENT_SUFFIXES:
        if suffix not in files:
            path.with_name(stem + suffix).unlink(missing_ok=True)
    for suffix, blob in files.items():
        target = path.with_name(stem + suffix)
        part = target.with_name(target.name + ".tmp")
        part.write_bytes(blob)
        part.replace(target)
    stored = {"key": key, "result": data}
    if files:
        stored["files"] = {suffix: stem + suffix for suffix in files}
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(json.dumps(stamped(stored)))
    tmp.replace(path)


def run_all(
    fn: Callable[..., Any],
    specs: Sequence[Any],
    args: Sequence[Any] = (),
    workers: int = 1,
    run_dir: Path | str | None = None,
    ray_address: str | None = None,
    progress: Callable[[Any], None] | None = None,
    result_type: type[JsonRecord] | None = None,
    inline: bool = False,
) -> list[Any]:
    """``[fn(spec, *args) for spec in specs]``, run as described in the module docstring.

    Parameters
    ----------
    fn : callable
        A module-level function (it is pickled to the workers); it may return its result as a
        `Stored`, with files to store beside it.
    specs : sequence
        One spec per run; its ``slug`` attribute names its stored result and must be unique.
    args : sequence
        Extra arguments, the same for every run (part of each stored result's key).
    workers : int
        Local processes (≥ 1); ignored with ``ray_address``.
    run_dir : path, optional
        Where results are stored and reused; without it nothing is stored.
    ray_address : str, optional
        Run the runs as Ray tasks (``pip install 'semloco[ray]'``) on: ``"HOST:PORT"``, the
        cluster whose head listens there (this machine one of its nodes); ``"auto"``, the
        cluster this machine belongs to; ``"local"``, a Ray started here for this call; or
        ``"ray://HOST:PORT"``, Ray Client from outside the cluster (needs ``ray[client]``).
    progress : callable, optional
        Called with each new result as it arrives (not for reused ones).
    result_type : JsonRecord subclass, optional
        The record ``fn`` returns: stored results are read back with its ``from_json``, so
        every result in the list is one, and a stored result it refuses is run again (without
        it, stored results come back as dicts).
    inline : bool
        With one worker, run the runs one after another in this process instead of a fresh
        process each: a script needs no ``if __name__ == "__main__":`` guard and its policy
        objects need not pickle. A run computes the same numbers either way where nothing
        else in the process changes them (`semloco.bench.procs` lists what the fresh process
        fixes: BLAS and OpenMP threads, hash seed, address randomisation).
    """
    if workers < 1:
        raise ValueError(f"workers must be ≥ 1, got {workers}")
    slugs = [s.slug for s in specs]
    if len(set(slugs)) != len(slugs):
        raise ValueError("two runs share a name; their stored results would overwrite each other")
    run_dir = Path(run_dir) if run_dir is not None else None
    key_of = {i: run_key(s, args) for i, s in enumerate(specs)}
    results = _stored_results(slugs, key_of, run_dir, result_type)
    todo = [i for i in range(len(specs)) if i not in results]

    def done(i: int, result: Any) -> None:
        files = None
        if isinstance(result, Stored):
            result, files = result.result, result.files
        results[i] = result
        if run_dir is not None:
            store(run_dir / f"{slugs[i]}.json", key_of[i], result, files)
        if progress:
            progress(result)

    if run_dir is not None:  # the runs' failure records are stored beside them
        fn = KeepRecords(fn)
    if ray_address is not None:
        _run_on_ray(fn, specs, todo, args, ray_address, done)
    elif todo and workers == 1 and inline:
        for i in todo:
            done(i, fn(specs[i], *args))
    elif todo:
        _run_in_processes(fn, specs, todo, args, workers, done)
    return [results[i] for i in range(len(specs))]


def _run_in_processes(fn, specs, todo, args, workers: int, done) -> None:
    from semloco.bench.procs import reproducible_pool

    # every run in a fresh, reproducible process whatever the worker count: serial and
    # parallel runs give the same numbers
    with reproducible_pool(workers) as pool:
        futures = {pool.submit(fn, specs[i], *args): i for i in todo}
        for fut in as_completed(futures):
            done(futures[fut], fut.result())


def _stored_results(slugs, key_of, run_dir: Path | None, result_type) -> dict[int, Any]:
    """The runs already stored for their keys, by index (as ``result_type`` records if given)."""
    results = {}
    for i, name in enumerate(slugs):
        stored = load_stored(run_dir / f"{name}.json", key_of[i]) if run_dir else None
        if stored is not None and result_type is not None:
            stored = _as_record(result_type, stored)
        if stored is not None:
            results[i] = stored
    return results


def _as_record(result_type: type[JsonRecord], stored: Any) -> JsonRecord | None:
    try:
        return result_type.from_json(stored)
    except ValueError:
        return None  # not a result of this benchmark (edited, or another version's): run it again


def _call(fn: Callable[..., Any], spec: Any, *args: Any) -> Any:
    return fn(spec, *args)


def _run_on_ray(fn, specs, todo, args, address: str, done) -> None:
    try:
        import ray
    except ImportError as err:
        raise ValueError("--ray needs Ray: pip install 'semloco[ray]'") from err
    # "local" starts a Ray of its own even where a cluster runs; anything else finds one
    ray.init(address=address, ignore_reinit_error=True)
    remote = ray.remote(_call)  # a function: Ray takes no callable object (`KeepRecords`)
    pending = {remote.remote(fn, specs[i], *args): i for i in todo}
    while pending:
        ready, _ = ray.wait(list(pending), num_returns=1)
        for ref in ready:
            done(pending.pop(ref), ray.get(ref))


@dataclass(frozen=True)
class Runs(Generic[R]):
    """What `run_specs` returns: the results in spec order and the wall time of the batch (s)."""

    results: tuple[R, ...]
    wall_s: float

    def __post_init__(self) -> None:
        if not self.wall_s >= 0.0:
            raise ValueError(f"wall_s must be ≥ 0, got {self.wall_s}")


def run_specs(
    fn: Callable[..., R],
    specs: Sequence[Any],
    result_type: type[R],
    args: Sequence[Any] = (),
    *,
    workers: int = 1,
    run_dir: Path | str | None = None,
    ray_address: str | None = None,
    progress: Callable[[R], None] | None = None,
    inline: bool = False,
) -> Runs[R]:
    """Run a benchmark's specs (stored runs reused) into typed results: `run_all` with a record.

    The specs carry what their stored results are keyed by (the digests of the terrain
    physics and the checkpoint, the controller settings), so a change of any runs them
    again. Parameters as for `run_all`; every result, stored or new, is a ``result_type``.
    """
    started = time.perf_counter()
    results = run_all(
        fn, specs, args, workers, run_dir, ray_address, progress, result_type=result_type, inline=inline
    )
    return Runs(tuple(results), time.perf_counter() - started)


def physics_digest(trail: str, catalogue_path: str | None = None, foot_contact: str | None = None) -> str:
    """Digest of the trail's terrain classes (safe speeds included) and of what the feet stand
    on (``foot_contact``; None: the world's default) for stored-run keys, from the catalogue at
    ``catalogue_path`` (None: the shipped one)."""
    from semloco.terrain import load_catalogue, load_trail
    from semloco.terrain.catalogue import catalogue_digest
    from semloco.terrain.foot_ground import DEFAULT_FOOT_CONTACT, contact_tag

    catalogue = load_catalogue(catalogue_path)
    classes = [catalogue[name] for name in load_trail(trail, catalogue).terrains()]
    return catalogue_digest(classes) + contact_tag(foot_contact or DEFAULT_FOOT_CONTACT)
