"""One line of ``robot-app check``: a subject, what was found about it, and what to do where it is wrong.

A subject has several findings (the arm's mode, quality, cycle, priority, link statistics); the
line shows them all and takes the worst level among them, so each device is one line.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass


class Level(enum.IntEnum):
    OK = 0
    WARN = 1  # a capture runs, but this deserves a look
    FAIL = 2  # a capture would stop on this


@dataclass(frozen=True)
class Finding:
    level: Level
    found: str
    todo: str = ""  # what to do about it, where the level is not OK


def ok(found: str) -> Finding:
    return Finding(Level.OK, found)


def warn(found: str, todo: str) -> Finding:
    return Finding(Level.WARN, found, todo)


def fail(found: str, todo: str) -> Finding:
    return Finding(Level.FAIL, found, todo)


@dataclass(frozen=True)
class CheckLine:
    subject: str
    findings: tuple[Finding, ...]

    @property
    def level(self) -> Level:
        return max(finding.level for finding in self.findings)

    def __str__(self) -> str:
        found = ", ".join(finding.found for finding in self.findings)
        todo = "; ".join(f.todo for f in self.findings if f.level is not Level.OK and f.todo)
        return f"{self.level.name:<4} {self.subject}: {found}" + (f" -> {todo}" if todo else "")
