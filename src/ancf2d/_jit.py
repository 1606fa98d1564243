"""numba for ancf2d's compiled loops: where the compiled code is cached, how it is loaded, and
the first-run notice.

Every compiled function of the package is decorated with :func:`njit` from here, which is
numba's ``njit`` with these differences:

* **A cache that always works.** numba caches next to the source (``__pycache__``) or, when
  that is read-only, in the user's cache folder under HOME. Where neither is writable (a
  read-only install run by a user without a writable HOME) numba refuses to cache and raises
  "cannot cache function ...: no locator available", so nothing would run. Then the cache goes
  to a private folder in the temporary directory (``numba.config.CACHE_DIR``), or, where that
  is not writable either, the functions run uncached (compiled in every process); either way
  one line on stderr says so. A ``NUMBA_CACHE_DIR`` set by the user is left alone.
* **Cheaper loading from the cache.** numba's loader first initialises its whole compiler
  (every typing and lowering registry, ~0.1-0.2 s per process) although loading compiled code
  needs only the runtime; ancf2d's functions skip that (the compiler is still initialised as
  usual before anything is compiled). Where :mod:`ancf2d._fastload` applies, the runtime's
  helper module is loaded from the cache too, and the cached functions' linking bitcode is not
  parsed. A function's cache (numba checks its folder by writing a file there) is set up when
  the function is first compiled or loaded, not at import: a scene uses a few of them (and
  where fast loading applies, each folder is checked once in a process).
* **NumPy's error model.** A float division by zero gives ±inf or nan, as in NumPy, instead
  of raising ZeroDivisionError: numba's default ("python") tests every divisor, and those
  branches keep LLVM from optimising the element loops (the 1222 force loop took 2.2 times as
  long with them). The solvers test their results for finiteness, and the factorisations test
  their pivots, before anything is divided by them.
* **A notice while compiling** (:func:`announce_compilation`, used by the command line): one
  line on stderr when a process has to compile, i.e. on the first run after installing or
  changing the package; nothing when everything comes from the cache.
"""

import getpass
import os
import sys
import tempfile

from ._numba_import import numba  # before anything of numba: without PyYAML until needed

event = numba.core.event

_NOTICE = ("ancf2d: compiling the solver, first run only (some 20 s; "
           "'ancf2d warmup' does it ahead) ...")


def _note(message):
    print(f"ancf2d: {message}", file=sys.stderr)


def _probe():  # a function of this package's folder, to ask numba where it would cache
    return 0


def _cache_locatable():
    """Whether numba finds a writable cache folder for this package's functions."""
    from numba.core.caching import FunctionCache

    from ._fastload import locating

    try:
        with locating():
            FunctionCache(_probe)
    except RuntimeError:  # "no locator available"
        return False
    return True


def _private_cache_dir():
    """A writable folder of this user's own in the temporary directory, or None."""
    uid = os.getuid() if hasattr(os, "getuid") else getpass.getuser()
    path = os.path.join(tempfile.gettempdir(), f"ancf2d-numba-cache-{uid}")
    try:
        os.makedirs(path, mode=0o700, exist_ok=True)
        tempfile.TemporaryFile(dir=path).close()
    except OSError:
        return None
    return path


def _configure_cache():
    """True when compiled code can be cached (possibly in a fallback folder)."""
    if numba.config.CACHE_DIR:  # the user's choice
        return True
    try:
        if _cache_locatable():
            return True
    except Exception:  # noqa: BLE001 - numba internals changed: leave numba's own behaviour
        return True
    path = _private_cache_dir()
    if path is not None:
        numba.config.CACHE_DIR = path
        if _cache_locatable():
            _note(f"the package folder and HOME are read-only: compiled code is cached in "
                  f"{path}")
            return True
        numba.config.CACHE_DIR = ""
    _note("no writable folder for numba's cache (package folder, HOME, temporary directory): "
          "running uncached, compiling in every process")
    return False


CACHE = _configure_cache()


_CACHE_PATH = []  # the package's cache folder, found once


def _cache_path():
    if not _CACHE_PATH:
        from numba.core.caching import FunctionCache

        from ._fastload import locating

        with locating():
            _CACHE_PATH.append(FunctionCache(_probe).cache_path)
    return _CACHE_PATH[0]


def _initialize_runtime(target_context):
    """numba's runtime (NRT: array allocation and reference counting), which cached code calls:
    from the cache where :mod:`ancf2d._fastload` applies, else numba's ``rtsys.initialize``."""
    from numba.core.runtime import rtsys

    if rtsys._init:
        return
    from . import _fastload

    if _fastload.installed():
        from numba.core.compiler_lock import global_compiler_lock

        try:
            with global_compiler_lock:
                _fastload.initialize_runtime(target_context, _cache_path())
            return
        except Exception:  # noqa: BLE001 - numba internals changed: numba's own way below
            pass
    rtsys.initialize(target_context)


def _load_without_compiler(dispatcher):
    """Let ``dispatcher`` load its cached code without initialising numba's compiler."""
    cache = getattr(dispatcher, "_cache", None)
    try:
        from numba.core.runtime import rtsys  # noqa: F401 - the runtime is what loading needs

        load, guard = cache._load_overload, cache._guard_against_spurious_io_errors
    except (AttributeError, ImportError):  # another numba: its own loader
        return
    from ._fastload import install, loading

    def load_overload(sig, target_context):
        install()
        with loading():
            _initialize_runtime(target_context)
            with guard():
                loaded = load(sig, target_context)
        if loaded is None:  # to be compiled: numba's extensions first, as numba does
            from numba.core import entrypoints

            entrypoints.init_all()
        return loaded

    cache.load_overload = load_overload


def _nothing():
    pass


class _LazyCache:
    """A dispatcher's cache until it is first used: then numba's ``FunctionCache`` (with the
    loader of :func:`_load_without_compiler`) takes its place."""

    def __init__(self, dispatcher, fast):
        self._dispatcher, self._fast = dispatcher, fast

    def _create(self):
        from numba.core.caching import NullCache

        from ._fastload import locating

        dispatcher = self._dispatcher
        try:
            if self._fast:
                with locating():
                    dispatcher.enable_caching()
            else:
                dispatcher.enable_caching()
        except RuntimeError:  # "no locator available" for this function's folder
            _note(f"cannot cache {dispatcher.py_func.__qualname__}: compiled in every process")
            dispatcher._cache = NullCache()
        else:
            if self._fast:
                _load_without_compiler(dispatcher)
        return dispatcher._cache

    def __getattr__(self, name):
        return getattr(self._create(), name)


_TARGET_READY = []  # numba's target context exists (made by the first dispatcher)


def njit(function=None, **options):
    """numba's ``njit`` (keyword options only) with the cache handling of this module and
    NumPy's error model (see the module docstring)."""
    options.setdefault("error_model", "numpy")
    cache = bool(options.pop("cache", False)) and CACHE

    def decorate(py_function):
        from ._fastload import decorating

        # the process's first dispatcher creates numba's target context: quietly
        with decorating(quiet=not _TARGET_READY):
            dispatcher = numba.njit(**options)(py_function)
        _TARGET_READY[:] = [True]
        if cache:
            fast = os.environ.get("ANCF2D_NUMBA_FULL_LOAD") != "1"
            dispatcher._cache = _LazyCache(dispatcher, fast)
            if fast and hasattr(dispatcher, "_compilation_chain_init_hook"):
                # numba runs it (its extensions' entry points, ~4 ms) at a call from Python
                # that finds no loaded code, before even typing the arguments; ancf2d's take no
                # extension types, so it waits for a compilation (load_overload)
                dispatcher._compilation_chain_init_hook = _nothing
        return dispatcher

    return decorate if function is None else decorate(function)


class _Notice(event.Listener):
    """Prints the notice at the first compilation of the process. Object-mode blocks (the
    SuperLU calls) are compiled in every process on their first call, cache or not, in
    milliseconds: they are not what the notice is about."""

    def __init__(self):
        self.enabled, self.stream, self.shown = False, None, False

    def on_start(self, event):
        if self.shown or not self.enabled:
            return
        from numba.core.dispatcher import LiftedCode

        if isinstance(event.data.get("dispatcher"), LiftedCode):
            return
        self.shown = True
        print(_NOTICE, file=self.stream or sys.stderr, flush=True)

    def on_end(self, event):
        pass


_notice = _Notice()
event.register("numba:compile", _notice)


def announce_compilation(stream=None):
    """From now on print one line on ``stream`` (default: ``sys.stderr`` at the time) when this
    process starts compiling; at most once per process."""
    _notice.enabled, _notice.stream = True, stream


class EntryCache(dict):
    """Entry points (:func:`load_compiled`) by key, pickled empty: an entry point is code of
    this process, found again where it is next needed."""

    def __reduce__(self):
        return type(self), ()


def load_compiled(dispatcher, *args):
    """Load ``dispatcher``'s code for the types of ``args`` from the cache (compiling it where
    it is not cached) without calling it: solvers do this while they are set up, so that their
    solve time does not include it.

    Returns the code's entry point: a callable that converts its arguments by the types of
    ``args``, without numba's per-call dispatch on their types and without checking them (an
    array of another type is misread): only for calls whose arguments have those types by
    construction. Where numba gives no entry point, the dispatcher itself.
    """
    entry = dispatcher.compile(tuple(numba.typeof(value) for value in args))
    return entry if callable(entry) else dispatcher
