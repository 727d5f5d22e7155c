"""The classes of checks, each registered where it is defined (``CLS = check_class(...)``).

A class's name is what its lines carry (:attr:`CheckResult.cls`, the JSON ``"class"``);
:class:`CheckClass` is that name (a ``str``) declared once, with its section of
docs/checks.md (the report's order).  What uses the classes (a sweep's ``worst_<class>``
columns, :func:`rotframes.distributed.sweep`) takes them from :func:`registered`, so a new
class needs no list kept elsewhere.
"""

from __future__ import annotations

#: every class registered so far, by name
_CLASSES: dict[str, CheckClass] = {}


class CheckClass(str):
    """A class of checks: its name, its section of docs/checks.md, what it judges.

    Attributes
    ----------
    section : int
        Its section of docs/checks.md (the order of the report and of a sweep's columns).
    windowed : bool
        True: judged over the windows of any log (a simulated run included, so a sweep has
        a ``worst_<class>`` column of it); False: of a robot log's measured streams only.
    """

    section: int
    windowed: bool

    def __new__(cls, name: str, section: int, windowed: bool = True) -> CheckClass:
        self = super().__new__(cls, name)
        self.section, self.windowed = section, windowed
        return self

    def __getnewargs__(self) -> tuple[str, int, bool]:  # type: ignore[override]
        return (str(self), self.section, self.windowed)


def check_class(name: str, section: int, windowed: bool = True) -> CheckClass:
    """Register a class of checks (once, in the module that defines it).

    Parameters
    ----------
    name : str
        Its name in reports.
    section : int
        Its section of docs/checks.md.
    windowed : bool, optional
        Judged over the windows of any log (default), else of a robot log's streams.

    Returns
    -------
    CheckClass
        The name to give every line of the class (``judge(key, CLS, ...)``).

    Raises
    ------
    ValueError
        A name registered already.
    """
    if name in _CLASSES:
        raise ValueError(f"check class {name!r} registered twice")
    _CLASSES[name] = CheckClass(name, section, windowed)
    return _CLASSES[name]


def registered(windowed: bool | None = None) -> tuple[CheckClass, ...]:
    """The classes registered (those of the modules imported), in section order.

    Parameters
    ----------
    windowed : bool, optional
        Only the windowed classes (True), only the others (False); None: all.

    Returns
    -------
    tuple of CheckClass
    """
    return tuple(sorted((c for c in _CLASSES.values()
                         if windowed is None or c.windowed == windowed),
                        key=lambda c: (c.section, str(c))))


__all__ = ["CheckClass", "check_class", "registered"]
