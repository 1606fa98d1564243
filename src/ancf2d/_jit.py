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
* **Shared code of large callees** (``separate=True``). numba compiles a compiled callee into
  each caller: the caller's library links the callee's optimised IR (its whole call tree) and
  LLVM optimises and generates machine code for all of it again, at every level of callers,
  on the first run. A ``separate`` function's code is generated once, in its own library;
  compiled callers call it by its symbol (LLVM does not inline it, which is meant for loops
  whose own work dwarfs a call) and load it before themselves: the caller's cache entry names
  it, with the content hash of its source file, and a caller whose callee's file changed since
  is compiled again rather than loaded (numba by itself keeps a caller's stale copy).
* **A notice while compiling** (:func:`announce_compilation`, used by the command line): one
  line on stderr when a process has to compile, i.e. on the first run after installing or
  changing the package; nothing when everything comes from the cache.
"""

import functools
import gc
import getpass
import os
import sys
import tempfile
import threading

from ._numba_import import numba  # before anything of numba: without PyYAML until needed

event = numba.core.event

_NOTICE = ("ancf2d: compiling the solver, first run only (some 15 s; "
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


class _Stale(Exception):
    """A cached caller was compiled against a separate callee whose source has changed."""


def _source_stamp(module):
    """The content hash of a module's source file, as numba's cache index has it (None where
    the module has no readable source file: nothing of it is cached then)."""
    from numba.core.caching import _hash_source_file

    try:
        path = sys.modules[module].__file__
        st = os.stat(path)
        return _hash_source_file(path, st.st_mtime, st.st_size)
    except (AttributeError, KeyError, TypeError, OSError):
        return None


class _Require:
    """A compiled caller's need of one specialisation of a ``separate`` function, kept in the
    caller's cache entry (numba runs these before it loads the caller's object code, which
    refers to the callee's symbol): loads (or compiles) the callee first, and raises
    :class:`_Stale` where the callee is not the code the caller was compiled against (so that
    its calls keep the symbol and the ABI they were compiled for): where the callee's source
    file has changed since, or where the callee was compiled again since (``code``: the
    CRC-32 of its object code). A callee compiled again from the same source (its cache found
    stale, missing or damaged) gets new symbols, or the same ones with environments of another
    layout: a caller that linked it would abort in LLVM ("Symbol not found") or read one
    object for another."""

    def __init__(self, module, qualname, args, stamp, code=None):
        self.module, self.qualname, self.args, self.stamp = module, qualname, args, stamp
        self.code = code  # None: a requirement of an earlier version, without it (stale)

    def _key(self):
        return self.module, self.qualname, self.args, self.stamp, self.code

    def __eq__(self, other):
        return isinstance(other, _Require) and self._key() == other._key()

    def __hash__(self):
        return hash(self._key())

    def __reduce__(self):
        return _Require, self._key()

    def _dispatcher(self):
        return _by_reference(self.module, self.qualname)

    def __call__(self):
        target = self._dispatcher()
        if _source_stamp(self.module) != self.stamp:
            raise _Stale(f"{self.module}.{self.qualname} changed")
        target.compile(self.args)
        if self.code is None or _code_stamp(self.overload()) != self.code:
            raise _Stale(f"{self.module}.{self.qualname} compiled again")

    def overload(self):
        """The callee's compile result in this process (loaded before its caller), or None."""
        return self._dispatcher().overloads.get(self.args)


def _code_stamp(cres):
    """The CRC-32 of a compile result's object code (None where there is none)."""
    import zlib

    from ._entries import _object_code

    code = None if cres is None else _object_code(cres.library)
    return None if not code else zlib.crc32(code)


def _keep_requirements(dispatcher, separate):
    """Wrap ``dispatcher.add_overload`` so that each overload's library carries what a caller
    compiled against it must load first: the overloads' own requirements (for one loaded
    from the cache numba does not keep them on its library) and, where ``separate``, the
    overload itself; a separate overload's library is marked so that callers do not link it."""
    add_overload = dispatcher.add_overload

    def add(cres):
        add_overload(cres)
        library = cres.library
        if cres.objectmode or not hasattr(library, "_reload_init"):
            return
        library._reload_init.update(cres.reload_init or ())
        if separate:
            function = dispatcher.py_func
            requirement = _Require(function.__module__, function.__qualname__,
                                   tuple(cres.signature.args),
                                   _source_stamp(function.__module__), _code_stamp(cres))
            library._reload_init.add(requirement)
            library._ancf2d_separate = True

    dispatcher.add_overload = add


_LINKING_PATCHED = []


def _call_separate_by_symbol():
    """Let compiled callers leave a separate callee's library unlinked (idempotent): they
    declare its function (numba does anyway) and take over what it requires; the symbol is
    resolved against the callee's code, loaded first."""
    if _LINKING_PATCHED:
        return
    from numba.core.codegen import CPUCodeLibrary

    link = CPUCodeLibrary.add_linking_library

    def add_linking_library(self, library):
        if getattr(library, "_ancf2d_separate", False):
            library._ensure_finalized()
            self._reload_init.update(library._reload_init)
            return
        link(self, library)

    CPUCodeLibrary.add_linking_library = add_linking_library
    _LINKING_PATCHED.append(link)


_COMPILED_MODULES = {}  # module name -> its source file, for every module with a cached njit
_NEWEST = {}  # within the package or not -> (modules counted, newest source time, ns)


def _in_package(module):
    return module == "ancf2d" or module.startswith("ancf2d.")


def _newest_compiled_source(within_package):
    """The newest modification time (ns) of the source files of the modules that define
    cached compiled functions (those already imported): the package's alone where
    ``within_package`` (the package's code calls no other module's compiled functions, e.g.
    the tests'), else all. Times in the future are left out (a clock's skew must not make
    every cached function look stale)."""
    counted, newest = _NEWEST.get(within_package, (-1, -1))
    if counted != len(_COMPILED_MODULES):
        import time

        now, newest = time.time_ns(), -1
        for module, path in list(_COMPILED_MODULES.items()):
            if within_package and not _in_package(module):
                continue
            try:
                mtime = os.stat(path).st_mtime_ns
            except (OSError, TypeError):
                continue
            if mtime <= now:
                newest = max(newest, mtime)
        _NEWEST[within_package] = (len(_COMPILED_MODULES), newest)
    return newest


def _reject_stale(cache, module):
    """Let ``cache`` (of a function of ``module``) load nothing (so that numba compiles) for a
    stale cached caller: one compiled against a separate callee that is not the code it was
    compiled against (:class:`_Stale`), or one whose cached code is older than the source of
    any module with compiled functions that it may call (:func:`_newest_compiled_source`).
    numba checks only the function's own file, but its code holds the code of every compiled
    function it calls (inlined from other modules): one of those edited since would otherwise
    stay in it, with environments whose constants no longer match the callee's own code."""
    load = cache.load_overload
    cache_file = getattr(cache, "_cache_file", None)
    load_data = getattr(cache_file, "_load_data", None)
    data_path = getattr(cache_file, "_data_path", None)
    within = _in_package(module)
    if load_data is not None and data_path is not None:
        def checked_load_data(name):
            if os.stat(data_path(name)).st_mtime_ns < _newest_compiled_source(within):
                raise OSError("cached before a compiled module's source changed")  # a miss
            return load_data(name)

        cache_file._load_data = checked_load_data

    def load_overload(sig, target_context):
        try:
            return load(sig, target_context)
        except _Stale:
            return None

    cache.load_overload = load_overload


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
            _reject_stale(dispatcher._cache, dispatcher.py_func.__module__)
        return dispatcher._cache

    def __getattr__(self, name):
        return getattr(self._create(), name)


_TARGET_READY = []  # numba's target context exists (made by the first dispatcher)


def njit(function=None, *, separate=False, **options):
    """numba's ``njit`` (keyword options only) with the cache handling of this module and
    NumPy's error model; ``separate``: compiled callers call this function's one copy by its
    symbol (see the module docstring). The dispatcher is made where it is first used
    (:class:`_Deferred`)."""
    options.setdefault("error_model", "numpy")
    cache = bool(options.pop("cache", False)) and CACHE

    def decorate(py_function):
        if cache:
            module = sys.modules.get(py_function.__module__)
            _COMPILED_MODULES[py_function.__module__] = getattr(module, "__file__", None)
        return _Deferred(py_function, options, separate, cache)

    return decorate if function is None else decorate(function)


def _dispatcher(py_function, options, separate, cache):
    """numba's dispatcher of ``py_function``, with this module's cache and requirements."""
    from ._fastload import decorating

    # the process's first dispatcher creates numba's target context: quietly
    with decorating(quiet=not _TARGET_READY):
        dispatcher = numba.njit(**options)(py_function)
    _TARGET_READY[:] = [True]
    _keep_requirements(dispatcher, separate)
    if cache:
        fast = os.environ.get("ANCF2D_NUMBA_FULL_LOAD") != "1"
        dispatcher._cache = _LazyCache(dispatcher, fast)
        if fast and hasattr(dispatcher, "_compilation_chain_init_hook"):
            # numba runs it (its extensions' entry points, ~4 ms) at a call from Python
            # that finds no loaded code, before even typing the arguments; ancf2d's take no
            # extension types, so it waits for a compilation (load_overload)
            dispatcher._compilation_chain_init_hook = _nothing
    return dispatcher


class _Deferred:
    """A compiled function whose numba dispatcher is made where it is first used: called,
    asked for anything but its Python function and names, or typed by numba (as a global of a
    function being compiled). Making a dispatcher takes ~50 µs (its signature, compiler and
    cache objects, and for the process's first numba's target context); a process that links
    stored entries (:func:`load_compiled`) needs only the Python function, and makes none of
    the ~50 the package defines."""

    def __init__(self, py_function, options, separate, cache):
        functools.update_wrapper(self, py_function)
        self.py_func = py_function
        self._making = (options, separate, cache)
        self._made = None

    def _create(self):
        made = self._made
        if made is None:
            with _MAKING:
                if self._made is None:
                    self._made = _dispatcher(self.py_func, *self._making)
            made = self._made
        return made

    def __call__(self, *args, **kwargs):
        return (self._made or self._create())(*args, **kwargs)

    def __getattr__(self, name):
        if name.startswith("__") or name in ("_made", "_making", "py_func"):
            raise AttributeError(name)
        return getattr(self._create(), name)

    def __reduce__(self):  # by reference, as numba's dispatchers of module functions
        return _by_reference, (self.py_func.__module__, self.py_func.__qualname__)

    def __repr__(self):
        return f"<compiled {self.py_func.__module__}.{self.py_func.__qualname__}>"


def _by_reference(module, qualname):
    import importlib

    target = importlib.import_module(module)
    for name in qualname.split("."):
        target = getattr(target, name)
    return target


_MAKING = threading.RLock()


def _typeof_deferred(value, context):
    from numba.core.typing.typeof import typeof_impl

    return typeof_impl(value._create(), context)


numba.core.typing.typeof.typeof_impl.register(_Deferred)(_typeof_deferred)


class _Notice(event.Listener):
    """Prints the notice at the first compilation of the process. Object-mode blocks (lifted
    code; ancf2d's own SuperLU calls are a C callback now, :mod:`ancf2d.sparse_call`) compile in
    every process at their first call, cache or not, in milliseconds: they are not what the
    notice is about."""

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


class _BeforeLowering(event.Listener):
    """Installs :func:`_call_separate_by_symbol` at the first compilation of the process."""

    def on_start(self, event):
        _call_separate_by_symbol()

    def on_end(self, event):
        pass


class _CollectorFrozen(event.Listener):
    """numba's compiler makes and drops many objects, and the garbage collector's walks over
    every object of the process took ~10 % of a first static run through the Python API (the
    command line pauses the collector while it sets up). While the outermost compilation runs,
    the objects made before it are frozen (``gc.freeze``), so that collections go over the
    compiler's own objects only; they return to the collector when it ends."""

    def __init__(self):
        self.depth = 0

    def on_start(self, event):
        self.depth += 1
        if self.depth == 1:
            gc.freeze()

    def on_end(self, event):
        self.depth -= 1
        if self.depth == 0:
            gc.unfreeze()


_notice = _Notice()
event.register("numba:compile", _BeforeLowering())
event.register("numba:compile", _notice)
event.register("numba:compile", _CollectorFrozen())


def announce_compilation(stream=None):
    """From now on print one line on ``stream`` (default: ``sys.stderr`` at the time) when this
    process starts compiling; at most once per process."""
    _notice.enabled, _notice.stream = True, stream


class EntryCache(dict):
    """Entry points (:func:`load_compiled`) by key, pickled empty: an entry point is code of
    this process, found again where it is next needed."""

    def __reduce__(self):
        return type(self), ()


def _target_context():
    from numba.core.registry import cpu_target

    return cpu_target.target_context


def _argument_types(args):
    """numba's types of call arguments, the package's record classes registered first (else
    numba composes each class's MRO at its first typing, ~0.4 ms a class)."""
    from . import _fastload

    _fastload.register_record_types()
    return tuple(numba.typeof(value) for value in args)


def load_compiled(dispatcher, *args):
    """Load ``dispatcher``'s code for the types of ``args`` from the cache (compiling it where
    it is not cached) without calling it: solvers do this while they are set up, so that their
    solve time does not include it. A stored entry (:mod:`ancf2d._entries`, found by the
    arguments' :func:`~ancf2d._entries.signature`, without typing them through numba) is
    linked where one is valid; otherwise numba loads (or compiles) the code, and the entry is
    stored for the next process.

    Returns the code's entry point: a callable that converts its arguments by the types of
    ``args``, without numba's per-call dispatch on their types and without checking them (an
    array of another type is misread): only for calls whose arguments have those types by
    construction. Where numba gives no entry point, the dispatcher itself.
    """
    from . import _entries

    signature = _entries.signature(args) if CACHE and _entries.enabled() else None
    if signature is not None:
        entry = _entries.load(dispatcher, signature)
        if entry is not None:
            return entry
    types = _argument_types(args)
    entry = dispatcher.compile(types)
    if not callable(entry):
        return dispatcher
    if signature is not None:
        _entries.store(dispatcher, types, signature)
    return entry


def prepare(dispatcher, *args):
    """Load ``dispatcher``'s code for the types of ``args`` into the dispatcher itself (from
    numba's cache; compiled where it is not cached), for solvers whose calls go through the
    dispatcher: set up so that their solve time does not include the loading."""
    dispatcher.compile(_argument_types(args))
