"""A pytest plugin (entry point ``pytest11``): ``*.test.yaml`` files are collected beside
Python tests, one pytest item per case, a failure shown as ``skillweave test`` shows it."""

from __future__ import annotations

import pytest

from skillweave.errors import RunError
from skillweave.shell.testcases import SUFFIX, load_suite
from skillweave.userfiles import UserFileError


def pytest_collect_file(file_path, parent):
    if file_path.name.endswith(SUFFIX):
        return CaseFile.from_parent(parent, path=file_path)
    return None


class CaseFailed(RunError):
    """A case whose expectations the run contradicted; carries the result."""

    def __init__(self, result):
        super().__init__(result.case.name)
        self.result = result


class CaseFile(pytest.File):
    def collect(self):
        try:
            suite = load_suite(self.path)
        except UserFileError as e:
            raise self.CollectError(str(e)) from None
        for case in suite.cases:
            yield CaseItem.from_parent(self, name=case.name, case=case)


class CaseItem(pytest.Item):
    def __init__(self, *, case, **kwargs):
        super().__init__(**kwargs)
        self.case = case

    def runtest(self) -> None:
        from skillweave.shell.testrun import run_case  # the runners load with the first case run, not with pytest

        result = run_case(self.case)
        if not result.passed:
            raise CaseFailed(result)

    def repr_failure(self, excinfo, style=None):
        if isinstance(excinfo.value, CaseFailed):
            return "\n".join(excinfo.value.result.failure_lines())
        return super().repr_failure(excinfo, style=style)

    def reportinfo(self):
        return self.path, self.case.line - 1, f"{self.case.suite.name}: {self.case.name} [{self.case.level}]"
