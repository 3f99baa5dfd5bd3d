"""Re-stamp stored records with the code fingerprints of today's files, where only neutral code changed.

Two uses, one rule.  A record names the code it ran by a hash of each file it
loaded (:mod:`studies.runner.solvers`): first by the file's bytes, since the
long-runs change by its syntax without docstrings (:mod:`scene.code`).  This
script takes a revision REV whose code produced the records and rewrites the
fingerprint of every record that REV's files match, to the hashes of the
files as they are now, under the new scheme:

* converting byte hashes to syntax hashes (REV = the commit the records came
  from: nothing but the hash changes);
* carrying records across a change that cannot change a result (REV = the
  commit before it), such as the long-runs hooks in both solvers' time loops,
  which only read a flag and write checkpoints.  Whether a change is neutral is
  not this script's to judge: ``python -m studies NAME --verify N`` recomputes
  N of the re-stamped records afterwards and reports any drift; what was
  verified is written in docs/studies.md "Long cases".

A record that REV's files do not match (stale already, or of other code) is
left as it is.  Each re-stamped record says so under
``provenance.code_restamped`` (from which commit, when, by this script; a list
once a record has been re-stamped twice).

Run: ``python -m studies.migrations.code_fingerprints --from REV [--results DIR] [--dry-run]``.
"""
from __future__ import annotations

import argparse
import hashlib
import json
import subprocess
import sys
from pathlib import Path

from scene import provenance
from scene.code import HASH_SCHEME, code_text
from scene.files import write_json_atomic
from studies.runner import solvers


def _at_revision(rev: str, name: str, cache: dict) -> bytes | None:
    if (rev, name) not in cache:
        done = subprocess.run(["git", "show", f"{rev}:{name}"], cwd=provenance.REPOSITORY, capture_output=True)
        cache[rev, name] = done.stdout if done.returncode == 0 else None
    return cache[rev, name]


def _hash(data: bytes, scheme: str | None) -> str:
    if scheme == HASH_SCHEME:
        try:
            data = code_text(data.decode("utf-8")).encode()
        except (SyntaxError, UnicodeDecodeError, ValueError):
            pass
    return hashlib.sha256(data).hexdigest()[:16]


def restamped(record: dict, rev: str, commit: str, cache: dict) -> dict | None:
    """The record with today's fingerprint, or None if REV's code did not produce it."""
    code = record.get("code") or {}
    files, scheme = code.get("files") or {}, code.get("scheme")
    for name, stored in files.items():
        data = _at_revision(rev, name, cache)
        if data is None or _hash(data, scheme) != stored:
            return None
    solver = solvers.get(record["solver"])
    today = solvers.all_sources(solver)
    if any(name not in today for name in files):
        return None                                  # a file it loaded is gone: it must rerun
    fingerprint = solvers.fingerprint({name: today[name] for name in files})
    if fingerprint["files"] == files and scheme == HASH_SCHEME:
        return None                                  # already today's
    out = dict(record, code=fingerprint)
    note = {"from": commit, "scheme_before": scheme or "bytes", "date": provenance.now(),
            "by": "studies/migrations/code_fingerprints.py"}
    earlier = record["provenance"].get("code_restamped")        # a record re-stamped before keeps that note
    notes = ([] if earlier is None else earlier if isinstance(earlier, list) else [earlier]) + [note]
    out["provenance"] = {**record["provenance"], "code_restamped": notes[0] if len(notes) == 1 else notes}
    return out


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="code_fingerprints", description=__doc__.split("\n")[0])
    parser.add_argument("--from", dest="rev", required=True, help="the revision whose code produced the records")
    parser.add_argument("--results", default=str(provenance.REPOSITORY / "results"))
    parser.add_argument("--dry-run", action="store_true")
    args = parser.parse_args(argv)
    done = subprocess.run(["git", "rev-parse", "--short", args.rev], cwd=provenance.REPOSITORY,
                          capture_output=True, text=True)
    if done.returncode != 0:
        print(f"code_fingerprints: no revision {args.rev!r}", file=sys.stderr)
        return 2
    commit, cache, counts = done.stdout.strip(), {}, {"restamped": 0, "left": 0}
    for path in sorted(Path(args.results).glob("*/cases/*.json")):
        record = json.loads(path.read_text())
        new = restamped(record, commit, commit, cache)
        if new is None:
            counts["left"] += 1
            continue
        counts["restamped"] += 1
        if not args.dry_run:
            write_json_atomic(path, new)
    print(f"code_fingerprints: {counts['restamped']} records re-stamped from {commit}, "
          f"{counts['left']} left as they were" + (" (dry run: nothing written)" if args.dry_run else ""))
    return 0


if __name__ == "__main__":
    sys.exit(main())
