"""Loading numba's cached code in a fresh process without the work numba repeats each time.

A process that only loads ancf2d's cached functions (every run after the first) spends most of
its set-up in numba's loader. Some of its steps are repeated identically in every process, or
at every load, and are not needed by a process that does not compile; here they are done once
and reused:

* **the runtime's helper module.** numba compiles its reference-counting helpers (NRT:
  ``NRT_incref``, ``NRT_decref``, ``NRT_MemInfo_data_fast``, ...) with LLVM in every process
  before any array-using code runs (``rtsys.initialize``, ~20 ms). Its object code is kept in
  the cache folder (``ancf2d-nrt-<key>.bin``, keyed by numba, llvmlite, Python and the CPU) and
  loaded like any cached function;
* **the linking bitcode of each cached function.** numba's cache holds a function's object code
  and the LLVM bitcode of its whole call tree, which it parses on every load (~10 ms for the
  Newton loop) to list the symbols it defines and to have it at hand should new code link
  against it. The symbols are read from the object code's ELF symbol table instead, and the
  bitcode is parsed only when something is compiled against the function;
* **numba's own modules behind the code's environments.** Each compiled function carries an
  environment holding its module's globals; loading one of numba's array or arithmetic helpers
  (``np.empty``, ``min``, array expressions) imports its module (``numba.np.arrayobj`` pulls in
  numba's string and character-sequence code, ~25 ms). Compiled nopython code reads only an
  environment's constants, never its globals (those serve object mode), so for a numba module
  that is not imported yet the environment gets its constants now and the module's globals
  once anything is compiled in the process;
* **the codegen's magic tuple.** Every cache lookup keys its entry by the target's triple, host
  CPU name and features (``CPUCodegen.magic_tuple``), and asks LLVM for the host CPU's name
  each time (~0.1 ms a load); the tuple is kept per codegen for the CPU name and features
  configured (for every lookup of the process: nothing else in it changes);
* **the type of each record class.** numba types a call's arguments in Python where they are
  not arrays or numbers: a NamedTuple record (:mod:`ancf2d.compiled.abi`) by its class, found
  in numba's ``typeof_impl`` (a ``functools.singledispatch``) by composing the class's MRO
  with every registered type, ~0.4 ms at the first call with each class. The record classes
  are registered there with the handler numba finds for them (its tuple handler: they
  derive from ``tuple`` alone), so that they are found at once;
* **the LLVM lock's events.** numba broadcasts an event at every entry to and exit from
  llvmlite (~3 µs a call, some 400 calls to load a solver) for the timers of its compilations'
  metadata; a load from the cache has no such metadata, and the dispatcher's timer that
  listens then records nothing. While ancf2d's code loads and nothing else listens to them
  (only numba's own timers), those events are not sent; nor while the first dispatcher of the
  process creates numba's target context (~300 calls: LLVM's set-up, the runtime's symbols),
  where no compilation, and so no timer, is under way (:class:`decorating`);
* **the signature of each compiled function.** numba finds it twice as it creates the
  function's dispatcher; the second time is the first's result (:class:`decorating`);
* **the cache folder's check.** numba finds each function's cache folder by trying its
  locators in turn, each checked by writing (and deleting) a temporary file there (~0.25 ms a
  function). While ancf2d's functions set up their caches (:class:`locating`), a folder that
  passed that check in this process is not checked again; a folder that failed it is (numba
  then takes the next locator, e.g. a read-only package's user-wide folder), and saving a
  compiled function always checks its folder as numba does.

All touch numba internals. They are switched on only for the numba versions listed in
:data:`TESTED` (and where every internal they use is found), only while ancf2d's own functions
are loaded, and never with ``ANCF2D_NUMBA_FULL_LOAD=1``; anything unexpected falls back to
numba's own path for that function. ``tests/test_jit.py`` checks them against numba's results.
"""

import hashlib
import os
import struct
import sys
import tempfile
import threading
import weakref
import zlib

import numba

#: numba (major, minor) versions whose internals this module was checked against.
TESTED = {(0, 68)}

_state = threading.local()  # .active: an ancf2d function is being loaded in this thread;
#                              .locating: an ancf2d function's cache is being set up


def _version():
    try:
        return tuple(int(part) for part in numba.__version__.split(".")[:2])
    except ValueError:
        return None


def _internals():
    """The numba objects used here, or None where one is missing."""
    try:
        from llvmlite import binding as ll
        from numba.core import codegen, environment
        from numba.core.runtime import _nrt_python, nrtdynmod, rtsys

        library = codegen.JITCodeLibrary
        for owner, name in ((library, "_unserialize"), (library, "_get_module_for_linking"),
                            (library, "enable_object_caching"),
                            (library, "_set_compiled_object"),
                            (library, "_finalize_final_module"),
                            (library, "serialize_using_object_code"),
                            (codegen.CPUCodegen, "magic_tuple"),
                            (nrtdynmod, "create_nrt_module"), (_nrt_python, "c_helpers"),
                            (rtsys, "_init"), (ll, "add_symbol"), (ll, "parse_bitcode"),
                            (environment, "_rebuild_env"), (environment, "lookup_environment"),
                            (environment.Environment, "_memo")):
            getattr(owner, name)
    except (ImportError, AttributeError):
        return None
    return ll, codegen, nrtdynmod, _nrt_python, rtsys


def enabled():
    """Whether the fast loading applies to this numba."""
    return (os.environ.get("ANCF2D_NUMBA_FULL_LOAD") != "1" and _version() in TESTED
            and _internals() is not None)


# -- symbols defined by object code ----------------------------------------------------------
def elf_symbols(data):
    """(defined, undefined): names of the symbols an ELF64 little-endian relocatable object
    defines (functions, data; not files or sections) and of those it refers to without
    defining them; None for any other object format."""
    if len(data) < 64 or data[:4] != b"\x7fELF" or data[4] != 2 or data[5] != 1:
        return None
    (shoff,) = struct.unpack_from("<Q", data, 0x28)
    shentsize, shnum = struct.unpack_from("<HH", data, 0x3A)
    if shentsize != 64 or shoff + shnum * 64 > len(data):
        return None
    sections = [struct.unpack_from("<IIQQQQIIQQ", data, shoff + 64 * i) for i in range(shnum)]
    defined, undefined = set(), set()
    for _, kind, _, _, offset, size, link, _, _, entsize in sections:
        if kind != 2 or entsize != 24:  # SHT_SYMTAB, Elf64_Sym
            continue
        strings = sections[link][4]
        for name, info, _, index, _, _ in struct.iter_unpack("<IBBHQQ",
                                                             data[offset:offset + size]):
            if name == 0 or (info & 0xF) in (3, 4):  # unnamed; section, file
                continue
            end = data.index(b"\0", strings + name)
            (undefined if index == 0 else defined).add(data[strings + name:end].decode())
    return defined, undefined


def elf_defined_symbols(data):
    """Names of the symbols an ELF64 little-endian relocatable object defines (functions,
    data; not files or sections), or None for any other object format."""
    symbols = elf_symbols(data)
    return None if symbols is None else symbols[0]


def _lazy_unserialize(original):
    """JITCodeLibrary._unserialize for object code, without parsing the linking bitcode while
    ancf2d's functions load (numba's own otherwise)."""

    def unserialize(cls, codegen, state):
        name, kind, data = state
        if kind != "object" or not getattr(_state, "active", False):
            return original(cls, codegen, state)
        object_code, shared_bitcode = data
        symbols = elf_defined_symbols(object_code)
        if not symbols:
            return original(cls, codegen, state)
        self = codegen.create_library(name)
        self.enable_object_caching()
        self._set_compiled_object(object_code)
        self._ancf2d_object = object_code  # for a stored entry (ancf2d._entries)
        self._ancf2d_bitcode = shared_bitcode  # parsed by _get_module_for_linking if needed
        self._finalize_final_module()
        codegen._engine._defined_symbols |= symbols
        return self

    return classmethod(unserialize)


def _parse_on_demand(original, ll):
    """JITCodeLibrary._get_module_for_linking that first parses a lazily kept bitcode."""

    def get_module_for_linking(self):
        bitcode = getattr(self, "_ancf2d_bitcode", None)
        if bitcode is not None and self._shared_module is None:
            self._shared_module = ll.parse_bitcode(bitcode)
            self._ancf2d_bitcode = None
        return original(self)

    return get_module_for_linking


# -- environments of numba's own modules -----------------------------------------------------
_pending = []  # (weak reference to an environment, module whose globals it still lacks)


def _deferred_environments(original, environment):
    """environment._rebuild_env that does not import a numba module only to hand its globals to
    nopython code (which never reads them) while ancf2d's functions load."""

    def rebuild_env(modname, consts, env_name):
        if (not getattr(_state, "active", False) or modname in sys.modules
                or not modname.startswith("numba.")):
            return original(modname, consts, env_name)
        env = environment.lookup_environment(env_name)
        if env is not None:
            return env
        env = environment.Environment({"__name__": modname})
        env.consts[:] = consts
        env.env_name = env_name
        environment.Environment._memo[env_name] = env
        defer_globals(env, modname)
        return env

    # pickled by reference, as numba's own (environments are pickled into the cache with it)
    rebuild_env.__module__, rebuild_env.__qualname__ = original.__module__, original.__qualname__
    rebuild_env.__name__ = original.__name__
    return rebuild_env


def defer_globals(env, modname):
    """Let ``env`` (made with only ``__name__`` as its globals) get its module's globals where
    anything is compiled in the process (:func:`complete_environments`)."""
    _pending.append((weakref.ref(env), modname))


def complete_environments():
    """Give the environments made by :func:`_deferred_environments` their module's globals
    (before anything is compiled: what numba would have given them)."""
    import importlib

    while _pending:
        reference, modname = _pending.pop()
        env = reference()
        if env is not None:
            env.globals.update(importlib.import_module(modname).__dict__)


class _BeforeCompiling:
    """numba:compile listener: completes the environments first."""

    def on_start(self, event):
        complete_environments()

    def on_end(self, event):
        pass


# -- the codegen's magic tuple --------------------------------------------------------------
def _kept_magic_tuple(original):
    """CPUCodegen.magic_tuple computed once per codegen (and configured CPU name)."""

    def magic_tuple(self):
        key = (numba.config.CPU_NAME, numba.config.CPU_FEATURES)
        kept = self.__dict__.get("_ancf2d_magic")
        if kept is None or kept[0] != key:
            kept = (key, original(self))
            self._ancf2d_magic = kept
        return kept[1]

    return magic_tuple


# -- the record classes in numba's typeof ----------------------------------------------------
def register_records(classes):
    """Register NamedTuple classes (deriving from ``tuple`` alone) in numba's ``typeof_impl``
    with numba's tuple handler, the one its dispatch would find for them; returns those
    registered."""
    try:
        from numba.core.typing.typeof import typeof_impl

        handler = typeof_impl.registry[tuple]
    except (ImportError, AttributeError, KeyError):
        return []
    done = []
    for cls in classes:
        if cls.__mro__ == (cls, tuple, object) and cls not in typeof_impl.registry:
            typeof_impl.register(cls)(handler)
            done.append(cls)
    return done


_RECORDS_REGISTERED = []


def register_record_types():
    """:func:`register_records` for the package's record classes, once (where fast loading
    applies): before arguments are typed by a process that may not load through numba."""
    if not _RECORDS_REGISTERED and enabled():
        register_records(_record_classes())
        _RECORDS_REGISTERED.append(True)


def _record_classes():
    from .compiled import abi

    return [value for value in vars(abi).values()
            if isinstance(value, type) and issubclass(value, tuple) and value is not tuple
            and hasattr(value, "_fields")]


# -- the runtime's helper module -------------------------------------------------------------
def host_target():
    """(magic tuple, target machine options) of numba's JIT code generator for this CPU, as
    ``JITCPUCodegen`` gives them (``magic_tuple()``: triple, CPU name, features; its
    ``_customize_tm_options`` with numba's optimisation level), without making numba's target
    context (~3 ms of a fresh process that only links stored code). Once per process."""
    if not _HOST:
        from llvmlite import binding as ll
        from numba.core import codegen

        codegen.initialize_llvm()  # (what numba's code generator does first)
        host = codegen.JITCPUCodegen.__new__(codegen.JITCPUCodegen)  # its methods, no state
        host._tm_features = host._customize_tm_features()
        options = {"opt": numba.config.OPT}
        host._customize_tm_options(options)
        _HOST.append(((ll.get_process_triple(), host._get_host_cpu_name(), host._tm_features),
                      options))
    return _HOST[0]


_HOST = []


def _nrt_path(cache_dir, magic_tuple):
    import llvmlite

    key = repr((numba.__version__, llvmlite.__version__, sys.version, sys.platform,
                magic_tuple, numba.config.OPT)).encode()
    return os.path.join(cache_dir, f"ancf2d-nrt-{hashlib.sha256(key).hexdigest()[:20]}.bin")


_MAGIC = b"ancf2d\x00\x03"
_HEADER = struct.Struct("<IQ")  # CRC-32 of the payload, length of its first part


def read_stored(path):
    """(first, second) part of a file written by :func:`write_stored` (the runtime module's
    object code and bitcode; a stored entry of :mod:`ancf2d._entries`), or None (missing,
    truncated or damaged: its checksum does not match)."""
    try:
        with open(path, "rb") as f:
            blob = f.read()
    except OSError:
        return None
    start = len(_MAGIC) + _HEADER.size
    if len(blob) < start or blob[:len(_MAGIC)] != _MAGIC:
        return None
    checksum, length = _HEADER.unpack_from(blob, len(_MAGIC))
    payload = memoryview(blob)[start:]
    if length > len(payload) or zlib.crc32(payload) != checksum:
        return None
    return bytes(payload[:length]), bytes(payload[length:])


def write_stored(path, object_code, bitcode):
    """Write the two parts atomically, with a checksum that finds a damaged or truncated file
    (CRC-32: a quarter of SHA-256's time on the entries' few hundred kB, read at every start;
    a read-only folder: nothing is written)."""
    payload = object_code + bitcode
    blob = _MAGIC + _HEADER.pack(zlib.crc32(payload), len(object_code))
    temporary = None
    try:
        fd, temporary = tempfile.mkstemp(dir=os.path.dirname(path), prefix=".ancf2d-stored-")
        with os.fdopen(fd, "wb") as f:
            f.write(blob + payload)
        os.replace(temporary, path)
    except OSError:  # a read-only cache: compiled again next time, as numba does
        if temporary is not None:
            try:
                os.unlink(temporary)
            except OSError:
                pass


#: where this process's runtime helpers came from: None (numba's rtsys.initialize), "stored"
#: (the cache folder) or "compiled" (and stored)
runtime_source = None


def register_runtime_symbols():
    """Register the C functions of numba's runtime (``NRT_MemInfo_alloc``, ...) with LLVM under
    their names, as ``rtsys.initialize`` does: compiled code calls them by name."""
    ll, _, _, nrt_python, _ = _internals()
    for name, address in nrt_python.c_helpers.items():
        ll.add_symbol(name if name.startswith("_") else "NRT_" + name, address)


def register_helper_symbols():
    """Register with LLVM what numba's target context registers as it is made: ``Py_None``,
    numba's C helpers (``numba_*``), the built-in exceptions (``PyExc_*``) and the C math
    functions; for code linked without that context (:mod:`ancf2d._entries`; once per
    process). On a 32-bit machine the math functions need the context itself: made there."""
    from numba.core import base, externals, utils

    base._load_global_helpers()
    if utils.MACHINE_BITS == 32:
        from numba.core.registry import cpu_target

        cpu_target.target_context  # noqa: B018 - made for what it registers
    else:
        externals.c_math_functions.install(None)  # (the context is used on 32 bits only)


def initialize_runtime(target_context, cache_dir):
    """``rtsys.initialize(target_context)`` with the helper module from ``cache_dir`` (compiled
    and stored there when missing). Must run under numba's compiler lock."""
    ll, _, nrtdynmod, nrt_python, rtsys = _internals()
    if rtsys._init:
        return
    codegen_instance = target_context.codegen()
    path = _nrt_path(cache_dir, codegen_instance.magic_tuple())
    stored = read_stored(path)
    # what rtsys.initialize does before compiling the helpers
    if numba.config.NRT_STATS:
        nrt_python.memsys_enable_stats()
    register_runtime_symbols()
    global runtime_source
    if stored is not None:
        library = codegen_instance.unserialize_library(("nrt", "object", stored))
        runtime_source = "stored"
    else:
        module, library = nrtdynmod.create_nrt_module(target_context)
        library.enable_object_caching()
        library.add_ir_module(module)
        library.finalize()
        _, _, (object_code, bitcode) = library.serialize_using_object_code()
        write_stored(path, object_code, bitcode)
        runtime_source = "compiled"
    rtsys._library, rtsys._init = library, True


_installed = False


def installed():
    """Whether :func:`install` patched numba in this process."""
    return _installed


def install():
    """Patch numba's library loading (idempotent); False where it does not apply."""
    global _installed
    if _installed:
        return True
    if not enabled():
        return False
    import inspect

    ll, codegen, *_ = _internals()
    library = codegen.JITCodeLibrary
    unserialize = inspect.getattr_static(library, "_unserialize")
    if not isinstance(unserialize, classmethod):
        return False
    from numba.core import environment, event

    library._unserialize = _lazy_unserialize(unserialize.__func__)
    library._get_module_for_linking = _parse_on_demand(library._get_module_for_linking, ll)
    codegen.CPUCodegen.magic_tuple = _kept_magic_tuple(codegen.CPUCodegen.magic_tuple)
    environment._rebuild_env = _deferred_environments(environment._rebuild_env, environment)
    listener = type("Listener", (_BeforeCompiling, event.Listener), {})()
    event.register("numba:compile", listener)
    register_record_types()
    _installed = True
    return True


def _mute_lock_events():
    """Stop numba's LLVM-lock events where only numba's own timers listen to them; returns
    the list of llvmlite's lock callbacks to restore (None: nothing changed)."""
    try:
        from llvmlite.binding import ffi
        from numba.core import event

        lock = ffi.lib._lock
        listeners = event._registered.get("numba:llvm_lock", ())
        if any(not isinstance(listener, event.TimingListener) for listener in listeners):
            return None
        with lock._lock:
            callbacks = list(lock._cblist)
            kept = [pair for pair in callbacks
                    if getattr(pair[0], "__module__", None) != "numba.core.base"]
            if len(kept) == len(callbacks):
                return None
            lock._cblist[:] = kept
        return callbacks
    except (ImportError, AttributeError, TypeError):
        return None


def _restore_lock_events(callbacks):
    from llvmlite.binding import ffi

    lock = ffi.lib._lock
    with lock._lock:
        added = [pair for pair in lock._cblist if pair not in callbacks]  # meanwhile
        lock._cblist[:] = callbacks + added


class loading:
    """Context manager: ancf2d's code is being loaded in this thread (the lazy bitcode applies
    to it, and to nothing else in the process; numba's LLVM-lock events are not sent meanwhile
    where only its own timers listen)."""

    def __enter__(self):
        self.previous = getattr(_state, "active", False)
        _state.active = True
        self.muted = None if self.previous or not _installed else _mute_lock_events()

    def __exit__(self, *exc):
        if self.muted is not None:
            _restore_lock_events(self.muted)
        _state.active = self.previous


class quiet_llvm:
    """Context manager: numba's LLVM-lock events are not sent meanwhile where only its own
    timers listen (for code that calls llvmlite outside numba's compiler and loader)."""

    def __enter__(self):
        self.muted = _mute_lock_events()

    def __exit__(self, *exc):
        if self.muted is not None:
            _restore_lock_events(self.muted)


class decorating:
    """Context manager: a dispatcher is being created from a function (``njit``). numba finds
    the function's signature twice (for the dispatcher and for its compiler, ~30 µs each, at
    some 50 dispatchers a run): meanwhile, where fast loading applies, the second time is the
    first's result (a Signature is immutable). With ``quiet``, numba's LLVM-lock events are
    not sent meanwhile either where only numba's own timers listen (for the process's first
    dispatcher, which creates numba's target context: some 300 LLVM calls, nothing compiled
    or timed then)."""

    def __init__(self, quiet=False):
        self.quiet = quiet

    def __enter__(self):
        self.previous = getattr(_state, "signatures", None)
        if _install_signature():
            _state.signatures = {}
        self.muted = _mute_lock_events() if self.quiet and enabled() else None

    def __exit__(self, *exc):
        if self.muted is not None:
            _restore_lock_events(self.muted)
        _state.signatures = self.previous


_signatures = []  # numba's utils.pysignature, once replaced


def _signature_once(original):
    def pysignature(obj, *args, **kwargs):
        found = getattr(_state, "signatures", None)
        if found is None or args or kwargs:
            return original(obj, *args, **kwargs)
        kept = found.get(id(obj))
        if kept is None or kept[0] is not obj:
            kept = found[id(obj)] = (obj, original(obj))
        return kept[1]

    pysignature.__wrapped__ = original
    return pysignature


def _install_signature():
    if _signatures:
        return True
    if not enabled():
        return False
    import inspect

    from numba.core import utils

    if getattr(utils, "pysignature", None) is not inspect.signature:
        return False
    utils.pysignature = _signature_once(utils.pysignature)
    _signatures.append(inspect.signature)
    return True


# -- the cache folder's check ----------------------------------------------------------------
_verified = set()  # cache folders in which this process has written numba's check file
_checks = []  # numba's _CacheLocator.ensure_cache_path, once replaced


def _checked_once(original):
    """_CacheLocator.ensure_cache_path that, while ancf2d's caches are set up, checks a
    folder only where this process has not checked it successfully yet."""

    def ensure_cache_path(self):
        if not getattr(_state, "locating", False):
            return original(self)
        path = self.get_cache_path()
        if path not in _verified:
            original(self)  # raises OSError where the folder is not writable: not kept
            _verified.add(path)
        return None

    ensure_cache_path.__wrapped__ = original
    return ensure_cache_path


def _install_check():
    """Replace numba's ensure_cache_path (idempotent); False where it does not apply."""
    if _checks:
        return True
    if not enabled():
        return False
    import inspect

    try:
        from numba.core import caching

        locator = caching._CacheLocator
        original = inspect.getattr_static(locator, "ensure_cache_path")
        # every locator class of numba's uses the base class's check
        if any(inspect.getattr_static(cls, "ensure_cache_path") is not original
               for cls in caching.CacheImpl._locator_classes):
            return False
    except (ImportError, AttributeError):
        return False
    locator.ensure_cache_path = _checked_once(original)
    _checks.append(original)
    return True


class locating:
    """Context manager: ancf2d's function caches are being set up in this thread (numba's
    ``FunctionCache``); a cache folder already checked is not checked again meanwhile."""

    def __enter__(self):
        self.previous = getattr(_state, "locating", False)
        _state.locating = _install_check()

    def __exit__(self, *exc):
        _state.locating = self.previous
