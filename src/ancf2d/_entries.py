"""Compiled entry points linked straight from their machine code, without numba's loader.

A fresh process that finds its code in numba's cache still pays numba's loader for each entry
point (:func:`ancf2d._jit.load_compiled`): its index lookup, the unpickling of the compile
result (function descriptor, types, environments), its code library and dispatcher
book-keeping, and, once per process, its JIT engine's first code generation (for an empty
module) and the runtime's helper module. Together that is about twice what linking the
entries' machine code takes.

Once an entry has been loaded or compiled through numba, everything its calls need is known
and small: the object code of its library and of the ``separate`` callees it calls by symbol
(:mod:`ancf2d._jit`), the name of its CPython wrapper, and the environments (module name,
constants) its code reads. That is kept as a *stored entry* in numba's cache folder
(``ancf2d-entry-<key>.bin``, written atomically with a checksum). A later process adds the
object code to a JIT engine of its own (LLVM's MCJIT, as numba's, with the same target
options; numba's runtime helper module, stored by :mod:`ancf2d._fastload`, is its first
object, so that the engine never generates code) and makes the callable numba would
(``_dynfunc.make_function``), with the environments set where the code finds them. Neither
numba's target context nor any dispatcher is made for it: the engine takes the host's target
options and numba's helper symbols from :mod:`ancf2d._fastload`.

A stored entry is keyed by the function, the :func:`signature` of its arguments (made without
numba's typing), the versions of numba, llvmlite and Python and numba's optimisation and
bounds-check settings; it is used only for the CPU it was compiled for (numba's magic tuple:
triple, CPU name and features, kept in it). It holds the size and modification time of every
module of the package that was imported when it was stored (those include every module whose
code numba compiled into it) and is not used where any of them differs. A stale, missing or
damaged entry is never used: numba loads or compiles the function as before, and the entry is
stored again. What numba gives is itself never older than the source of any module with
compiled functions (:func:`ancf2d._jit._reject_stale`).

This applies only where :mod:`ancf2d._fastload` applies (the numba versions it was checked
against, not with ``ANCF2D_NUMBA_FULL_LOAD=1``), where numba's cache is in use, and not with
``ANCF2D_NUMBA_ENTRIES=0`` or ``NUMBA_NRT_STATS=1``. Anything unexpected (numba's own reload
hooks, object-mode code, a symbol or an environment the engine does not find) leaves that
function to numba.
"""

import ctypes
import hashlib
import os
import pickle
import sys
import threading

import numpy as np

_lock = threading.RLock()
_loaded = {}  # (module, qualname, signature) -> entry point, for this process
_state = {}  # "key", "target": this process's part of every key; "engine": the JIT engine
_stats = {}  # file -> (size, modification time), read once per process
_added = {}  # entry file -> its record once its code is in the engine; False: refused


def enabled():
    """Whether stored entries are used (and stored) in this process: not where numba counts
    its runtime's allocations (``NUMBA_NRT_STATS``, a debugging aid that needs numba's own
    runtime set-up)."""
    import numba

    from . import _fastload

    return (os.environ.get("ANCF2D_NUMBA_ENTRIES", "1") != "0" and not numba.config.NRT_STATS
            and _fastload.enabled())


# -- signatures, keys and freshness -----------------------------------------------------------
class _Unknown(Exception):
    """An argument :func:`signature` does not describe."""


_SCALARS = {bool: "b", int: "i", float: "f", complex: "c", type(None): "n"}


def _describe(value):
    kind = type(value)
    if kind is np.ndarray:
        dtype, flags = value.dtype, value.flags
        if dtype.fields is not None or dtype.kind not in "biufc":
            raise _Unknown
        return ("a", dtype.str, value.ndim, flags.c_contiguous, flags.f_contiguous,
                flags.writeable, flags.aligned)
    code = _SCALARS.get(kind)
    if code is not None:
        if code == "i" and not -2**63 <= value < 2**63:
            raise _Unknown  # numba types it as uint64 or not at all
        return code
    if isinstance(value, np.generic) and kind.__module__ == "numpy" and value.dtype.kind in "biufc":
        return ("s", value.dtype.str)
    if kind is tuple or (isinstance(value, tuple) and hasattr(kind, "_fields")):
        return (kind, *(_describe(item) for item in value))
    raise _Unknown


def signature(args):
    """A key of the numba types of call arguments, made without numba: equal signatures give
    equal types. numba's typing of the solvers' records costs about 1 ms in a fresh process;
    this, a few µs. Arrays by dtype, dimension, layout flags, writability and alignment (what
    numba's array type holds), Python and NumPy scalars by kind, tuples and the package's
    records by class and items. None where an argument is anything else (then the caller types
    the arguments through numba and no stored entry is used)."""
    try:
        return tuple(_describe(value) for value in args)
    except _Unknown:
        return None


def _spelled(signature_):
    """The signature with classes by module and qualified name (the same in every process)."""
    if isinstance(signature_, tuple):
        return tuple(_spelled(part) for part in signature_)
    if isinstance(signature_, type):
        return f"{signature_.__module__}.{signature_.__qualname__}"
    return signature_


def _versions():
    if "key" not in _state:
        import llvmlite
        import numba

        _state["key"] = (numba.__version__, llvmlite.__version__, sys.version, sys.platform,
                         numba.config.OPT, numba.config.BOUNDSCHECK)
    return _state["key"]


def _target():
    """numba's magic tuple of the CPU (triple, CPU name, features): what a record's code was
    compiled for (checked after reading)."""
    from ._fastload import host_target

    return host_target()[0]


def _path(function, signature_):
    from ._jit import _cache_path

    key = repr((function.__module__, function.__qualname__, _spelled(signature_),
                _versions())).encode()
    return os.path.join(_cache_path(),
                        f"ancf2d-entry-{hashlib.sha256(key).hexdigest()[:24]}.bin")


def _stat(path):
    if path not in _stats:
        try:
            st = os.stat(path)
            _stats[path] = (st.st_size, st.st_mtime_ns)
        except OSError:
            _stats[path] = None
    return _stats[path]


def _modules(own):
    """(file, size, modification time) of the module ``own`` and of every module of the
    package imported now."""
    paths = set()
    for name, module in list(sys.modules.items()):
        path = getattr(module, "__file__", None)
        if path and (name == own or name == "ancf2d" or name.startswith("ancf2d.")):
            paths.add(path)
    return sorted((path, *(_stat(path) or (-1, -1))) for path in paths)


def _fresh(modules):
    return all(_stat(path) == (size, mtime) for path, size, mtime in modules)


# -- storing ---------------------------------------------------------------------------------
def _object_code(library):
    code = getattr(library, "_ancf2d_object", None)  # loaded by ancf2d._fastload
    return code if code is not None else getattr(library, "_compiled_object", None)


def _environments(cres):
    found = cres.referenced_envs
    if found is None:  # compiled in this process: numba finds them when it caches
        found = cres._find_referenced_environments()
    return [cres.environment, *found]


def _record(dispatcher, types):
    """What the stored entry holds, or None where this overload is not for storing."""
    from ._jit import _Require

    cres = dispatcher.overloads.get(tuple(types))
    if cres is None or cres.objectmode or cres.lifted:
        return None
    parts = [cres]
    for requirement in sorted(getattr(cres.library, "_reload_init", ()), key=repr):
        if not isinstance(requirement, _Require):
            return None  # numba's own reload hooks: left to numba
        callee = requirement.overload()
        if callee is None:
            return None
        if all(callee.library is not part.library for part in parts):  # (a separate
            parts.append(callee)  # function's own library lists itself)
    objects, environments = [], {}
    for part in parts:
        code = _object_code(part.library)
        if not code:
            return None
        objects.append(bytes(code))
        for env in _environments(part):
            environments[env.env_name] = (env.globals.get("__name__"), list(env.consts))
    external = _external_symbols(objects)
    if external is None:
        return None
    return {"modules": _modules(dispatcher.py_func.__module__), "target": _target(),
            "objects": objects, "external": external,
            "wrapper": cres.fndesc.llvm_cpython_wrapper_name,
            "environment": cres.environment.env_name, "environments": environments}


def store(dispatcher, types, signature_):
    """Keep the entry of ``dispatcher`` for the numba ``types`` of arguments of
    :func:`signature` ``signature_`` (just loaded or compiled by numba) for later processes;
    nothing where it does not apply or the folder is read-only."""
    from . import _fastload

    try:
        record = _record(dispatcher, types)
        if record is not None:
            _fastload.write_stored(_path(dispatcher.py_func, signature_),
                                   pickle.dumps(record, protocol=pickle.HIGHEST_PROTOCOL), b"")
    except Exception:  # noqa: BLE001 - only a speed-up: numba's cache still has the code
        pass


# -- loading ---------------------------------------------------------------------------------
def _runtime():
    """numba's runtime helper module's object code, its C functions registered with LLVM under
    their names (once per process; None where that module is not stored yet)."""
    if "runtime" not in _state:
        from . import _fastload
        from ._jit import _cache_path

        runtime = _fastload.read_stored(_fastload._nrt_path(_cache_path(), _target()))
        if runtime is None:
            return None
        _fastload.register_runtime_symbols()
        _fastload.register_helper_symbols()
        _state["runtime symbols"] = _fastload.elf_defined_symbols(runtime[0]) or set()
        _state["runtime"] = runtime[0]
    return _state["runtime"]


def _engine():
    """This process's JIT engine for stored entries, with numba's runtime helper module as
    its first object (None where that module is not stored yet)."""
    if "engine" not in _state:
        from llvmlite import binding as ll

        from . import _fastload

        runtime = _runtime()
        if runtime is None:
            return None
        (triple, _, _), options = _fastload.host_target()  # numba's own machine's options
        machine = ll.Target.from_triple(triple).create_target_machine(**options)
        module = ll.parse_assembly("")
        engine = ll.create_mcjit_compiler(module, machine)
        engine.set_object_cache(lambda _module, _code: None,
                                lambda asked: runtime if asked is module else None)
        engine.finalize_object()  # the empty module's "code": the runtime's object
        _state["engine"] = engine
    return _state["engine"]


def _external_symbols(objects):
    """The symbols the objects refer to that none of them defines (None: not ELF objects)."""
    from ._fastload import elf_symbols

    defined, wanted = set(), set()
    for code in objects:
        symbols = elf_symbols(code)
        if symbols is None:
            return None
        defined |= symbols[0]
        wanted |= symbols[1]
    return sorted(wanted - defined)


def _resolvable(external):
    """Whether every symbol of ``external`` is defined by the runtime module or in the process
    (numba's and the package's registered symbols, CPython, the C library): an unresolved one
    would abort the process when the engine links the code. Symbols found are kept for the
    process (they stay where they are)."""
    from llvmlite import binding as ll

    if _runtime() is None:
        return False
    known = _state.setdefault("resolved", set(_state["runtime symbols"]))
    wanted = [name for name in external if name not in known]
    found = [name for name in wanted if ll.address_of_symbol(name)]
    known.update(found)
    return len(found) == len(wanted)


def _read(path):
    """The record stored at ``path`` where it is valid here (intact, for this CPU, no module
    of the package changed since), else None."""
    from . import _fastload

    stored = _fastload.read_stored(path)
    if stored is None:
        return None
    record = pickle.loads(stored[0])
    if record.get("target") != _target() or not _fresh(record["modules"]):
        return None
    return record


def _add_code(record):
    """Add the record's object code to the engine; whether it is linked (False: not
    linkable)."""
    from llvmlite import binding as ll

    engine = _engine()
    if engine is None or not _resolvable(record["external"]):
        return False
    for code in record["objects"]:
        engine.add_object_file(ll.ObjectFileRef.from_data(code))
    engine.finalize_object()
    return True


def _environment(name, modname, consts):
    """The process's environment ``name`` for code that reads ``consts`` from it by position:
    made where there is none; where one exists (made by numba or another entry), used where
    one list of constants begins the other (extended to ours where it is the shorter), else
    None: code reading another layout would take one object for another."""
    from numba.core import environment

    from . import _fastload

    env = environment.lookup_environment(name)
    if env is None:
        env = environment.Environment({"__name__": modname})
        env.consts[:] = consts
        env.env_name = name
        environment.Environment._memo[name] = env
        _fastload.defer_globals(env, modname)
        return env
    common = min(len(env.consts), len(consts))
    if any(a is not b and not (type(a) is type(b) and a == b)
           for a, b in zip(env.consts[:common], consts[:common], strict=True)):
        return None
    env.consts.extend(consts[common:])
    return env


def _entry_point(function, record):
    """The callable of linked code (its environments set where the code finds them), or
    None."""
    from numba import _dynfunc

    engine = _state["engine"]
    envs = {}
    for name, (modname, consts) in record["environments"].items():
        address = engine.get_global_value_address(name)
        if address:
            env = _environment(name, modname, consts)
            if env is None:
                return None
            envs[name] = env
            ctypes.c_void_p.from_address(address).value = id(env)
    wrapper = engine.get_function_address(record["wrapper"])
    own = envs.get(record["environment"])
    if not wrapper or own is None:
        return None
    return _dynfunc.make_function(sys.modules.get(function.__module__), function.__name__,
                                  f"compiled wrapper for {function.__qualname__!r}",
                                  wrapper, own, tuple(envs.values()))


def load(dispatcher, signature_):
    """The stored entry point of ``dispatcher`` for arguments of :func:`signature`
    ``signature_``, or None (not stored, stale, damaged or not applicable: numba's loader
    then)."""
    function = dispatcher.py_func
    key = (function.__module__, function.__qualname__, signature_)
    with _lock:
        if key in _loaded:
            return _loaded[key]
        from ._fastload import quiet_llvm

        try:
            with quiet_llvm():
                record = _added_record(_path(function, signature_))
                entry = None if record is None else _entry_point(function, record)
        except Exception:  # noqa: BLE001 - numba loads it instead
            return None
        if entry is not None:
            _loaded[key] = entry
        return entry


def _added_record(path):
    """The record of the entry file ``path`` with its code in the engine (added once per
    process), or None (not valid here)."""
    if path not in _added:
        record = _read(path)
        _added[path] = record if record is not None and _add_code(record) else False
    return _added[path] or None
