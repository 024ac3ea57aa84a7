"""Fast numeric evaluation of CasADi functions.

Every symbolic quantity of the planner (kinematics, the law (26), dynamics (8), ...) is
built once as a CasADi ``Function``. Calling a CasADi function from Python costs about
50 us per call, which is more than the whole control step may take, so this module
generates C code for the function, compiles it with the system C compiler into a shared
library cached under ``~/.cache/mobmanip_planner`` (keyed by a hash of the generated code)
and calls it through ``ctypes`` with preallocated numpy buffers (about 2 us per call).

When no C compiler is available the CasADi function is called directly: slower, same
numbers.
"""

from __future__ import annotations

import ctypes
import hashlib
import os
import shutil
import subprocess
import tempfile
from pathlib import Path

import casadi as ca
import numpy as np

_DOUBLE_P = ctypes.POINTER(ctypes.c_double)


def cache_dir() -> Path:
    """Folder of compiled functions (``MOBMANIP_CACHE_DIR`` overrides the default)."""
    root = os.environ.get("MOBMANIP_CACHE_DIR") or os.path.join(
        os.environ.get("XDG_CACHE_HOME") or os.path.expanduser("~/.cache"), "mobmanip_planner"
    )
    path = Path(root)
    path.mkdir(parents=True, exist_ok=True)
    return path


def compile_c_source(name: str, source: bytes) -> Path | None:
    """Compile C ``source`` into a shared library cached by its hash; None without a compiler."""
    compiler = shutil.which(os.environ.get("CC", "cc")) or shutil.which("gcc")
    if compiler is None:
        return None
    digest = hashlib.sha256(source + ca.__version__.encode()).hexdigest()[:20]
    library = cache_dir() / f"{name}_{digest}.so"
    if library.exists():
        return library
    with tempfile.TemporaryDirectory() as tmp:
        source_path = Path(tmp, f"{name}.c")
        source_path.write_bytes(source)
        partial = library.with_suffix(f".{os.getpid()}.tmp")
        result = subprocess.run(
            [compiler, "-O2", "-fPIC", "-shared", str(source_path), "-o", str(partial), "-lm"],
            capture_output=True,
            text=True,
        )
        if result.returncode != 0:
            return None
        os.replace(partial, library)  # atomic: parallel processes never load a half-written file
    return library


def generate_c(name: str, *functions: ca.Function) -> str:
    """C source of CasADi ``functions`` (one file, exported under their own names)."""
    with tempfile.TemporaryDirectory() as tmp:
        generator = ca.CodeGenerator(f"{name}.c", {"with_header": False})
        for function in functions:
            generator.add(function)
        cwd = os.getcwd()
        try:
            os.chdir(tmp)  # CasADi writes into the working directory
            generator.generate()
        finally:
            os.chdir(cwd)
        return Path(tmp, f"{name}.c").read_text()


def _compile(function: ca.Function) -> Path | None:
    """Generate and compile C code for ``function``; return the shared library path or None."""
    return compile_c_source(function.name(), generate_c(function.name(), function).encode())


class CompiledFunction:
    """A CasADi function evaluated through generated C code.

    ``f(*inputs)`` takes one array per CasADi input (any shape with the right number of
    elements, column-major as CasADi) and returns a tuple of dense numpy arrays, one per
    output, shaped ``(rows,)`` for column vectors and ``(rows, cols)`` otherwise. The returned
    arrays are fresh copies, safe to keep.
    """

    def __init__(self, function: ca.Function, compile_c: bool = True):
        self.function = function
        self.name = function.name()
        self._in_sizes = [function.nnz_in(i) for i in range(function.n_in())]
        self._out_shapes = []
        for i in range(function.n_out()):
            sparsity = function.sparsity_out(i)
            rows, cols = sparsity.size1(), sparsity.size2()
            self._out_shapes.append((rows,) if cols == 1 else (rows, cols))
        self._dense_out = [function.sparsity_out(i).is_dense() for i in range(function.n_out())]
        self._lib = None
        dense = self._densified()
        library = _compile(dense) if compile_c else None
        if library is not None:
            self._bind(library, dense)

    def _densified(self) -> ca.Function:
        """Same function with dense outputs so that C buffers map 1:1 to numpy arrays."""
        if all(self._dense_out):
            return self.function
        sym_in = self.function.mx_in()
        outs = [ca.densify(o) for o in self.function.call(sym_in)]
        return ca.Function(self.name, sym_in, outs)

    def _bind(self, library: Path, f: ca.Function) -> None:
        lib = ctypes.CDLL(str(library))
        entry = getattr(lib, self.name)
        entry.restype = ctypes.c_int
        entry.argtypes = [ctypes.c_void_p, ctypes.c_void_p, ctypes.c_void_p, ctypes.c_void_p, ctypes.c_int]
        self._in_buf = [np.zeros(max(n, 1)) for n in self._in_sizes]
        self._out_buf = [np.zeros(int(np.prod(s))) for s in self._out_shapes]
        # generated code uses arg/res beyond n_in/n_out as scratch: size them as CasADi says
        self._argv = (_DOUBLE_P * max(f.sz_arg(), len(self._in_buf)))(
            *[b.ctypes.data_as(_DOUBLE_P) for b in self._in_buf]
        )
        self._resv = (_DOUBLE_P * max(f.sz_res(), len(self._out_buf)))(
            *[b.ctypes.data_as(_DOUBLE_P) for b in self._out_buf]
        )
        self._iw = (ctypes.c_longlong * max(f.sz_iw(), 1))()
        self._w = np.zeros(max(f.sz_w(), 1))
        self._w_ptr = self._w.ctypes.data
        self._entry = entry
        self._call_args = (self._argv, self._resv, self._iw, self._w_ptr, 0)
        self._out_views = [b.reshape(s, order="F") for b, s in zip(self._out_buf, self._out_shapes)]
        self._lib = lib

    @property
    def compiled(self) -> bool:
        return self._lib is not None

    def __call__(self, *inputs):
        if len(inputs) != len(self._in_sizes):
            raise TypeError(f"{self.name} takes {len(self._in_sizes)} inputs, got {len(inputs)}")
        if self._lib is None:
            shapes = [self.function.size_in(i) for i in range(len(inputs))]
            outs = self.function.call(
                [np.asarray(x, dtype=float).reshape(s, order="F") for x, s in zip(inputs, shapes)]
            )
            return tuple(np.array(o.full()).reshape(s, order="F") for o, s in zip(outs, self._out_shapes))
        for buf, x in zip(self._in_buf, inputs):
            try:
                buf[:] = x  # 1-D input of the right size (the hot path)
            except ValueError:
                flat = np.ravel(np.asarray(x, dtype=float), order="F")
                if flat.size != buf.size and not (flat.size == 0 and buf.size == 1):
                    raise ValueError(
                        f"{self.name}: input of {flat.size} values where {buf.size} are expected"
                    ) from None
                buf[: flat.size] = flat
        if self._entry(*self._call_args) != 0:
            raise FloatingPointError(f"{self.name}: generated code reported an error")
        return tuple([v.copy() for v in self._out_views])
