"""The fuzz child process: ``python -m tests.fuzz.child <module> <scratch folder>``, case ids on stdin.

For each case it prints ``START <id>``, runs it (:func:`tests.fuzz.run_case`), and prints
``RESULT <json>``, flushing both, so that the parent knows which case a crash happened in.
"""

from __future__ import annotations

import dataclasses
import faulthandler
import importlib
import json
import os
import sys
import warnings
from pathlib import Path
from typing import Any

from tests.fuzz import Case, run_case

_keep: list[Any] = []


def main() -> None:
    # the protocol goes to the real stdout; what the readers print goes nowhere; a crash in a C
    # extension prints the Python stack on the real stderr, which the parent reads
    protocol = os.fdopen(os.dup(1), "w")
    _keep.append(os.fdopen(os.dup(2), "w"))  # faulthandler needs the file open for the life of the process
    faulthandler.enable(file=_keep[-1])
    sys.stdout = sys.stderr = open(os.devnull, "w")  # noqa: SIM115 (for the life of the process)
    module, scratch = sys.argv[1], Path(sys.argv[2])
    kinds = importlib.import_module(f"tests.fuzz.{module}").kinds()
    warnings.simplefilter("ignore")  # the readers' RuntimeWarnings are not the verdict
    for line in sys.stdin:
        if not line.strip():
            continue
        case = Case.parse(line.strip())
        print("START", case.id, file=protocol, flush=True)
        result = run_case(kinds[case.kind], case, scratch)
        data = dataclasses.asdict(result)
        data["case"] = case.id
        print("RESULT", json.dumps(data), file=protocol, flush=True)


if __name__ == "__main__":
    main()
