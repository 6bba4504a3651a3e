"""The contract between the sandbox and py-pde: module layers, and py-pde's calls on surface grids.

1. Imports run one way. The import graph of ``geometries`` and ``sandbox`` is read from their
   source with :mod:`ast` (every ``import`` / ``from ... import`` anywhere in a module,
   inside functions too, relative imports resolved; ``if TYPE_CHECKING:`` blocks left out)
   and must have no cycle among ``geometries.*`` modules; the layers of ``geometries`` are
   operators ← grid (beside it kinds: the names) ← base ← surfaces ← registry
   ← ``geometries/__init__``.
2. py-pde's common field and grid calls, call by call (:data:`CALLS`), on sphere, torus and
   plane grids with spectral and finite-volume operators, each checked against its right
   result on the surface, not merely run. Calls that cannot be right on a curved surface
   raise an error that names what to use instead.
"""

from __future__ import annotations

import ast
import functools
import json
import pickle
from pathlib import Path

import numpy as np
import pde
import pytest
from pde.fields.base import FieldBase
from pde.grids.base import GridBase
from scipy import stats
from scipy.sparse.linalg import expm_multiply
from scipy.special import sph_harm_y

import geometries
import geometries.grid
from geometries.fields import SurfaceScalarField, SurfaceTensor2Field, SurfaceVectorField

ROOT = Path(__file__).resolve().parents[1]

# --- 1. the import graph ------------------------------------------------------------------------


def _modules(package: str) -> dict[str, Path]:
    """Module name → source file for every module of ``package`` (a folder under ROOT)."""
    modules = {}
    for path in sorted((ROOT / package).rglob("*.py")):
        parts = list(path.relative_to(ROOT).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts.pop()
        modules[".".join(parts)] = path
    return modules


def _is_type_checking(test: ast.expr) -> bool:
    return (isinstance(test, ast.Name) and test.id == "TYPE_CHECKING") or (
        isinstance(test, ast.Attribute) and test.attr == "TYPE_CHECKING"
    )


def _imported(path: Path, name: str, known: set[str], type_checking: bool) -> set[str]:
    """The modules of ``known`` that module ``name`` imports anywhere in its source."""
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    found: set[str] = set()

    def visit(node: ast.AST) -> None:
        if isinstance(node, ast.If) and _is_type_checking(node.test) and not type_checking:
            for child in node.orelse:  # the else branch runs
                visit(child)
            return
        if isinstance(node, ast.Import):
            found.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                parts = package.split(".")
                parts = parts[: len(parts) - node.level + 1]
                base = ".".join(parts + ([node.module] if node.module else []))
            else:
                base = node.module or ""
            for alias in node.names:
                submodule = f"{base}.{alias.name}"
                found.add(submodule if submodule in known else base)
        for child in ast.iter_child_nodes(node):
            visit(child)

    visit(ast.parse(path.read_text(encoding="utf-8"), filename=str(path)))
    edges = set()
    for target in found:
        while target and target not in known:  # `import a.b.c` of a package's object
            target = target.rpartition(".")[0]
        if target and target != name:
            edges.add(target)
    return edges


def import_graph(
    packages: tuple[str, ...] = ("geometries", "sandbox"), type_checking: bool = False
) -> dict[str, set[str]]:
    """module → the modules (of ``packages``) it imports, from the source alone."""
    sources: dict[str, Path] = {}
    for package in packages:
        sources.update(_modules(package))
    known = set(sources)
    return {name: _imported(path, name, known, type_checking) for name, path in sources.items()}


def cycles(graph: dict[str, set[str]], prefix: str) -> list[list[str]]:
    """One cycle (a path that returns to its start) in each strongly connected component of
    more than one module among the modules named ``prefix`` or ``prefix.*``."""
    nodes = sorted(n for n in graph if n == prefix or n.startswith(prefix + "."))
    inside = set(nodes)
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    components: list[list[str]] = []

    def connect(v: str) -> None:  # Tarjan
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in sorted(graph[v] & inside):
            if w not in index:
                connect(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                component.append(w)
                if w == v:
                    break
            if len(component) > 1:
                components.append(sorted(component))

    for v in nodes:
        if v not in index:
            connect(v)
    return [_cycle_in(graph, set(component)) for component in components]


def _cycle_in(graph: dict[str, set[str]], component: set[str]) -> list[str]:
    """A cycle through the first module of a strongly connected component (BFS back to it)."""
    start = min(component)
    paths = {start: [start]}
    queue = [start]
    while queue:
        v = queue.pop(0)
        for w in sorted(graph[v] & component):
            if w == start:
                return [*paths[v], start]
            if w not in paths:
                paths[w] = [*paths[v], w]
                queue.append(w)
    return sorted(component)  # pragma: no cover - a component always has a cycle


def _describe(found: list[list[str]]) -> str:
    return "; ".join(" -> ".join(cycle) for cycle in found)


LAYERS = [
    # bottom first: a module may import only modules of lower layers (same layer: no)
    {"geometries.operators.threads"},
    {
        "geometries.operators",
        "geometries.operators.base",
        "geometries.expressions",
        "geometries.validation",
    },
    {
        "geometries.plugins",
        "geometries.fields",  # duck-types the surface grid: below it
        "geometries.operators.fourier",
        "geometries.operators.spherical_harmonics",
        "geometries.operators.finite_volume",
    },
    {"geometries.grid", "geometries.kinds"},
    {"geometries.base"},
    {"geometries.plane", "geometries.sphere", "geometries.torus", "geometries.revolution"},
    {"geometries.registry"},
    {"geometries"},
]
LAYER = {module: level for level, modules in enumerate(LAYERS) for module in modules}


def _upward(graph: dict[str, set[str]]) -> list[str]:
    """Imports between modules of LAYERS that do not go to a lower layer."""
    return sorted(
        f"{a} -> {b}"
        for a, targets in graph.items()
        if a in LAYER
        for b in targets
        if b in LAYER and LAYER[b] >= LAYER[a]
    )


def test_the_import_graph_sees_lazy_and_relative_imports_and_finds_cycles():
    graph = import_graph()
    # a lazy import inside a function, and relative imports at every depth
    assert "geometries.operators.spherical_harmonics" in graph["geometries.sphere"]
    assert "geometries.operators.base" in graph["geometries.operators.fourier"]
    assert "geometries.base" in graph["geometries"]
    toy = {"p.a": {"p.b"}, "p.b": {"p.c"}, "p.c": {"p.a"}, "p.d": {"p.a"}, "q": {"p.d"}}
    assert cycles(toy, "p") == [["p.a", "p.b", "p.c", "p.a"]]
    assert cycles({"p.a": {"p.b"}, "p.b": set()}, "p") == []


def test_geometries_has_no_import_cycle():
    found = cycles(import_graph(type_checking=False), "geometries")
    assert not found, f"import cycles in geometries: {_describe(found)}"


def test_geometries_imports_run_down_the_layers():
    """Every import, lazy ones included, goes to a lower layer (TYPE_CHECKING blocks aside)."""
    upward = _upward(import_graph(type_checking=False))
    assert not upward, f"imports against the layers: {upward}"
    graph = import_graph()
    assert not [
        f"{a} -> {b}"
        for a, targets in graph.items()
        if a.startswith("geometries")
        for b in targets
        if b == "sandbox" or b.startswith("sandbox.")
    ]
    # the grid layer gets the registry's lookup without importing it
    assert geometries.grid._geometry_factory == [geometries.get]


def test_geometries_annotations_follow_the_layers_too():
    graph = import_graph(type_checking=True)
    upward = _upward(graph)
    found = cycles(graph, "geometries")
    assert not upward and not found, f"upward: {upward}; cycles: {_describe(found)}"


def test_sandbox_has_no_import_cycle():
    """Listed for the sandbox too (its modules are still moving; none today)."""
    found = cycles(import_graph(type_checking=False), "sandbox")
    assert not found, f"import cycles in sandbox: {_describe(found)}"


# --- 2. py-pde's calls on surface grids ----------------------------------------------------------

R, R1, R2, LX, LY = 5.0, 3.0, 1.0, 20.0, 30.0
GRIDS = {
    "sphere-spectral": (lambda: geometries.Sphere(R), (64, 32), "spectral"),
    "sphere-fd": (lambda: geometries.Sphere(R), (64, 32), "fd"),
    "torus-spectral": (lambda: geometries.Torus(R1, R2), (64, 32), "spectral"),
    "torus-fd": (lambda: geometries.Torus(R1, R2), (64, 32), "fd"),
    "plane-spectral": (lambda: geometries.Plane(LX, LY), (32, 48), "spectral"),
    "plane-fd": (lambda: geometries.Plane(LX, LY), (32, 48), "fd"),
}


@functools.cache
def _grid(name: str) -> geometries.SurfaceGrid:
    make, shape, method = GRIDS[name]
    return make().make_grid(shape, method=method)


def _kind(grid) -> str:
    return grid.geometry.kind


KX, KY = 2 * np.pi * 2 / LX, 2 * np.pi * 1 / LY


def exact(grid) -> dict:
    """A smooth test function u on the grid's surface with its exact Δu, ∇u (orthonormal
    frame), ∫ u dω and the surface's area."""
    t1, t2 = grid.coordinate_arrays
    s, c = np.sin(t2), np.cos(t2)
    kind = _kind(grid)
    if kind == "sphere":
        # cos θ2 (l = 1) + sin²θ2 cos 2θ1 (l = 2) + cos²θ2 (l = 0, 2) + 1/2
        u = c + s**2 * np.cos(2 * t1) + c**2 + 0.5
        lap = (-2 * c - 6 * s**2 * np.cos(2 * t1) - 6 * (c**2 - 1 / 3)) / R**2
        du1 = -2 * s**2 * np.sin(2 * t1)
        du2 = -s + 2 * s * c * np.cos(2 * t1) - 2 * c * s
        grad = np.array([du1 / (R * s), du2 / R])
        area = 4 * np.pi * R**2
        integral = area * (1 / 3 + 0.5)
    elif kind == "torus":
        rho = R1 + R2 * c
        u = np.cos(2 * t1) * s + c + 0.3
        u11 = -4 * np.cos(2 * t1) * s
        u1 = -2 * np.sin(2 * t1) * s
        u2 = np.cos(2 * t1) * c - s
        u22 = -np.cos(2 * t1) * s - c
        lap = u11 / rho**2 + (-R2 * s * u2 + rho * u22) / (rho * R2**2)
        grad = np.array([u1 / rho, u2 / R2])
        area = 4 * np.pi**2 * R1 * R2
        integral = 2 * np.pi**2 * R2**2 + 0.3 * area
    else:
        x, y = t1, t2
        u = np.cos(KX * x + KY * y) + 0.5 * np.sin(2 * np.pi * y / LY) + 0.2
        ky = 2 * np.pi / LY
        lap = -(KX**2 + KY**2) * np.cos(KX * x + KY * y) - 0.5 * ky**2 * np.sin(ky * y)
        grad = np.array(
            [
                -KX * np.sin(KX * x + KY * y),
                -KY * np.sin(KX * x + KY * y) + 0.5 * ky * np.cos(ky * y),
            ]
        )
        area = LX * LY
        integral = 0.2 * area
    return {"u": u, "laplace": lap, "gradient": grad, "integral": integral, "area": area}


def _relative(a, b) -> float:
    return float(np.max(np.abs(np.asarray(a) - np.asarray(b))) / np.max(np.abs(b)))


def _tolerance(grid, spectral: float, fd: float) -> float:
    return spectral if grid.method == "spectral" else fd


def _field(grid, label: str | None = "u") -> pde.ScalarField:
    return pde.ScalarField(grid, exact(grid)["u"], label=label)


# each check: (grid, tmp_path) -> None, asserting the right result


def check_laplace(grid, tmp_path):
    e = exact(grid)
    lap = _field(grid).laplace(bc=None).data
    assert _relative(lap, e["laplace"]) < _tolerance(grid, 1e-11, 5e-2)


def check_gradient(grid, tmp_path):
    e = exact(grid)
    grad = _field(grid).gradient(bc=None)
    assert isinstance(grad, pde.VectorField)
    assert _relative(grad.data, e["gradient"]) < _tolerance(grid, 1e-11, 5e-2)


def check_divergence(grid, tmp_path):
    e = exact(grid)
    div = pde.VectorField(grid, e["gradient"]).divergence(bc=None).data
    assert _relative(div, e["laplace"]) < _tolerance(grid, 1e-10, 5e-2)


def check_integral(grid, tmp_path):
    e = exact(grid)
    integral = _field(grid).integral
    assert integral == pytest.approx(e["integral"], rel=_tolerance(grid, 1e-12, 1e-4))


def check_average(grid, tmp_path):
    e = exact(grid)
    average = _field(grid).average
    expected = e["integral"] / e["area"]
    assert average == pytest.approx(expected, rel=_tolerance(grid, 1e-12, 1e-4))


def check_interpolate(grid, tmp_path):
    """py-pde's multilinear interpolation in (θ1, θ2): second order, across the θ1 seam."""
    rng = np.random.default_rng(3)
    (lo1, hi1), _ = grid.axes_bounds
    errors = []
    for refine in (1, 2):
        fine = grid.geometry.make_grid(tuple(refine * n for n in grid.shape), grid.method)
        c2 = fine.axes_coords[1]  # between the first and last ring (not within half a cell
        points = np.stack(  # of a pole, where the cut in (θ1, θ2) is first order)
            [rng.uniform(lo1, hi1, 200), rng.uniform(c2[0], c2[-1], 200)], axis=-1
        )
        points[0, 0] = lo1 + 0.1 * fine.discretization[0]  # between the last and first column
        values = SurfaceScalarField(fine, exact(fine)["u"]).interpolate(points)
        errors.append(np.max(np.abs(values - _exact_u(fine, *points.T))))
    scale = np.max(np.abs(exact(grid)["u"]))
    assert errors[0] < 3e-2 * scale
    assert errors[1] < errors[0] / 3  # second order


def _exact_u(grid, t1, t2):
    s, c = np.sin(t2), np.cos(t2)
    kind = _kind(grid)
    if kind == "sphere":
        return c + s**2 * np.cos(2 * t1) + c**2 + 0.5
    if kind == "torus":
        return np.cos(2 * t1) * s + c + 0.3
    return np.cos(KX * t1 + KY * t2) + 0.5 * np.sin(2 * np.pi * t2 / LY) + 0.2


def check_image_data_and_plot(grid, tmp_path):
    field = _field(grid)
    image = field.get_image_data()
    np.testing.assert_array_equal(image["data"], field.data)
    np.testing.assert_array_equal(image["x"], grid.axes_coords[0])
    np.testing.assert_array_equal(image["y"], grid.axes_coords[1])
    assert image["extent"] == [*grid.axes_bounds[0], *grid.axes_bounds[1]]
    assert (image["label_x"], image["label_y"]) == tuple(grid.axes)
    field.plot(action="none")
    field.to_file(str(tmp_path / "u.png"))
    assert (tmp_path / "u.png").stat().st_size > 0


def check_copy(grid, tmp_path):
    field = _field(grid)
    copy = field.copy()
    assert copy.grid == grid and copy.label == "u"
    np.testing.assert_array_equal(copy.data, field.data)
    copy.data[0, 0] += 1
    assert copy.data[0, 0] != field.data[0, 0]
    surface = SurfaceScalarField(grid, field.data, label="u")
    assert type(surface.copy()) is SurfaceScalarField


def check_to_file(grid, tmp_path):
    h5py = pytest.importorskip("h5py")
    path = tmp_path / "u.h5"
    _field(grid).to_file(str(path))
    with h5py.File(path, "r") as file:
        (dataset,) = file.values()
        np.testing.assert_array_equal(dataset[...], exact(grid)["u"])
        grid_state = json.loads(dataset.attrs["grid"])
        assert grid_state["class"] == "SurfaceGrid"
        assert grid_state["geometry"] == grid.geometry.description


def check_from_file(grid, tmp_path):
    pytest.importorskip("h5py")
    path = tmp_path / "u.h5"
    field = _field(grid)
    field.to_file(str(path))
    again = FieldBase.from_file(str(path))
    assert isinstance(again, pde.ScalarField)
    assert again.grid == grid and again.label == "u"
    np.testing.assert_array_equal(again.data, field.data)
    np.testing.assert_array_equal(again.laplace(None).data, field.laplace(None).data)
    # a surface field records its class and comes back as one
    SurfaceScalarField(grid, field.data, label="u").to_file(str(path))
    assert type(FieldBase.from_file(str(path))) is SurfaceScalarField


def check_file_storage(grid, tmp_path):
    """py-pde's FileStorage (HDF5) of a short DiffusionPDE run, read back."""
    pytest.importorskip("h5py")
    path = tmp_path / "run.h5"
    state = _field(grid)
    storage = pde.FileStorage(str(path))
    dt = 1e-4  # explicit Euler: stable next to the poles of the fd sphere
    result = pde.DiffusionPDE(diffusivity=1.0, bc="auto_periodic_neumann").solve(
        state,
        t_range=0.02,
        dt=dt,
        solver="euler",
        backend="numpy",  # numba would compile a stepper for each grid (10 s)
        tracker=storage.tracker(0.01),
    )
    storage.close()
    stored = pde.FileStorage(str(path), write_mode="read_only")
    assert len(stored) == 3 and stored.grid == grid
    np.testing.assert_allclose(stored.times, [0, 0.01, 0.02])
    np.testing.assert_array_equal(stored[0].data, state.data)
    np.testing.assert_array_equal(stored[-1].data, result.data)
    assert stored[-1].integral == pytest.approx(state.integral, rel=1e-9)


def check_smooth(grid, tmp_path):
    """field.smooth(σ) = exp(σ²Δ/2) in the grid's basis, keeping ∫ u dω."""
    sigma = 0.9
    kind = _kind(grid)
    t1, t2 = grid.coordinate_arrays
    if kind == "sphere":
        for l, m in [(1, 0), (2, 1), (5, 3), (8, 2)]:
            y = np.real(sph_harm_y(l, m, t2, t1))
            smoothed = SurfaceScalarField(grid, y).smooth(sigma).data
            expected = y * np.exp(-(sigma**2) * l * (l + 1) / (2 * R**2))
            assert _relative(smoothed, expected) < _tolerance(grid, 1e-12, 1e-3), (l, m)
    elif kind == "plane":
        mode = np.cos(KX * t1 + KY * t2)
        smoothed = SurfaceScalarField(grid, mode).smooth(sigma).data
        expected = mode * np.exp(-(sigma**2) * (KX**2 + KY**2) / 2)
        assert _relative(smoothed, expected) < _tolerance(grid, 1e-12, 2e-2)
        # vectors on the flat plane: component by component
        vector = SurfaceVectorField(grid, np.array([mode, 2 * mode]))
        np.testing.assert_allclose(vector.smooth(sigma).data[1], 2 * smoothed, atol=1e-12)
    else:
        u = exact(grid)["u"]
        smoothed = SurfaceScalarField(grid, u).smooth(sigma).data
        matrix = geometries.Torus(R1, R2).make_grid(grid.shape, "fd").operators.laplace_matrix()
        reference = expm_multiply(0.5 * sigma**2 * matrix, u.ravel()).reshape(grid.shape)
        # fd: the same operator, so equal to round-off; spectral: the discretisation error
        # of the fd Laplacian, which 3x finer cells (whose centres include these) cut ~9x
        assert _relative(smoothed, reference) < _tolerance(grid, 2e-2, 1e-11)
        if grid.method == "spectral":
            fine = geometries.Torus(R1, R2).make_grid((3 * grid.shape[0], 3 * grid.shape[1]), "fd")
            a, b = fine.coordinate_arrays
            v = _exact_u(fine, a, b)
            fine_reference = expm_multiply(
                0.5 * sigma**2 * fine.operators.laplace_matrix(), v.ravel()
            ).reshape(fine.shape)[1::3, 1::3]
            assert _relative(smoothed, fine_reference) < 2e-3
    # ∫ u dω is kept, smoothing damps, σ = 0 is the identity, out= and label= work
    field = SurfaceScalarField.random_normal(grid, rng=np.random.default_rng(5))
    smoothed = field.smooth(sigma, label="smooth")
    assert type(smoothed) is SurfaceScalarField
    assert smoothed.label == "smooth" and smoothed.grid == grid
    assert smoothed.integral == pytest.approx(field.integral, abs=1e-10 * grid.volume)
    assert np.var(smoothed.data) < np.var(field.data)
    np.testing.assert_allclose(field.smooth(0).data, field.data, atol=1e-12)
    out = field.copy()
    assert field.smooth(sigma, out=out) is out
    np.testing.assert_allclose(out.data, smoothed.data, atol=1e-12)
    with pytest.raises(ValueError, match="sigma"):
        field.smooth(-1.0)
    if kind != "plane":
        with pytest.raises(ValueError, match="connection Laplacian"):
            field.gradient(None).smooth(sigma)


def check_random_normal(grid, tmp_path):
    rng = np.random.default_rng(7)
    field = pde.ScalarField.random_normal(grid, mean=2.0, std=3.0, rng=rng)
    n = field.data.size
    assert abs(field.data.mean() - 2.0) < 4 * 3.0 / np.sqrt(n)
    assert abs(field.data.std() - 3.0) < 4 * 3.0 / np.sqrt(2 * n)
    # "physical": the variance scales with the inverse cell volume (the surface's)
    physical = pde.ScalarField.random_normal(grid, std=3.0, scaling="physical", rng=rng)
    assert abs((physical.data * np.sqrt(grid.cell_volumes)).std() - 3.0) < 4 * 3.0 / np.sqrt(2 * n)


def check_from_expression(grid, tmp_path):
    """The surface fields parse with the whitelist of geometries.expressions (sympy would
    evaluate the text as Python); py-pde's own classes are py-pde's."""
    axis = grid.axes[1]
    cos = np.cos(grid.coordinate_arrays[1])
    field = SurfaceScalarField.from_expression(grid, f"a*cos({axis})", consts={"a": 2.0}, label="f")
    assert type(field) is SurfaceScalarField and field.label == "f"
    np.testing.assert_array_equal(field.data, 2.0 * cos)
    again = grid.field_from_expression(f"a*cos({axis})", {"a": 2.0}, label="f")
    assert type(again) is SurfaceScalarField and again.label == "f"
    np.testing.assert_array_equal(again.data, field.data)
    vector = SurfaceVectorField.from_expression(grid, [f"cos({axis})", "0.5"])
    np.testing.assert_array_equal(vector.data, [cos, np.full(grid.shape, 0.5)])
    tensor = SurfaceTensor2Field.from_expression(grid, [["1", "0"], ["0", f"cos({axis})"]])
    np.testing.assert_array_equal(tensor.data[1, 1], cos)
    np.testing.assert_array_equal(tensor.data[0, 0], 1.0)
    for call in (
        lambda: grid.field_from_expression("__import__('os')"),
        lambda: SurfaceScalarField.from_expression(grid=grid, expression="__import__('os')"),
        lambda: SurfaceVectorField.from_expression(grid, ["__import__('os')", "0"]),
    ):
        with pytest.raises(ValueError, match="unexpected character"):
            call()
    with pytest.raises(ValueError, match="user_funcs"):
        SurfaceScalarField.from_expression(grid, "f(1)", user_funcs={"f": abs})
    with pytest.raises(ValueError, match="2 expressions"):
        SurfaceVectorField.from_expression(grid, ["1"])
    # other grids keep py-pde's own
    cartesian = pde.CartesianGrid([[0, 1]], 4)
    assert pde.ScalarField.from_expression(cartesian, "2*x").data[0] == pytest.approx(0.25)
    assert SurfaceScalarField.from_expression(cartesian, "2*x").data[0] == pytest.approx(0.25)


def check_get_random_point(grid, tmp_path):
    """Uniform over the surface area, in each of py-pde's coordinates."""
    rng = np.random.default_rng(11)
    points = np.array([grid.get_random_point(coords="grid", rng=rng) for _ in range(4000)])
    assert np.all(grid.contains_point(points, coords="grid"))
    kind = _kind(grid)
    if kind == "sphere":  # area element sin θ2: cos θ2 uniform in [−1, 1]
        assert stats.kstest(np.cos(points[:, 1]), stats.uniform(-1, 2).cdf).pvalue > 1e-3
        # the parameter-uniform distribution is rejected: the test can tell
        assert stats.kstest(points[:, 1], stats.uniform(0, np.pi).cdf).pvalue < 1e-6
    elif kind == "torus":  # density (R1 + R2 cos θ2)/(2π R1)
        cdf = lambda t: (R1 * t + R2 * np.sin(t)) / (2 * np.pi * R1)  # noqa: E731
        assert stats.kstest(points[:, 1], cdf).pvalue > 1e-3
        assert stats.kstest(points[:, 1], stats.uniform(0, 2 * np.pi).cdf).pvalue < 1e-6
    else:
        assert stats.kstest(points[:, 1], stats.uniform(0, LY).cdf).pvalue > 1e-3
    assert stats.kstest(points[:, 0], stats.uniform(*grid.axes_bounds[0]).cdf).pvalue > 1e-3
    cartesian = grid.get_random_point(coords="cartesian", rng=np.random.default_rng(1))
    assert cartesian.shape == (3,) and grid.contains_point(cartesian)
    cell = grid.get_random_point(coords="cell", rng=np.random.default_rng(1))
    assert np.all((cell >= 0) & (cell <= grid.shape))
    grid_point = grid.get_random_point(coords="grid", rng=np.random.default_rng(1))
    np.testing.assert_allclose(grid.transform(cell, "cell", "grid"), grid_point)
    np.testing.assert_allclose(grid.transform(grid_point, "grid", "cartesian"), cartesian)
    assert grid.get_random_point(boundary_distance=1.0, rng=rng).shape == (3,)
    with pytest.raises(ValueError, match="boundary_distance"):
        grid.get_random_point(boundary_distance=-1)
    with pytest.raises(ValueError, match="coords"):
        grid.get_random_point(coords="polar")


def check_contains_point(grid, tmp_path):
    (lo1, hi1), (lo2, hi2) = grid.axes_bounds
    inside = np.array([[lo1 - 7.0, 0.5 * (lo2 + hi2)], [hi1 + 1.0, lo2], [lo1, hi2]])
    assert np.all(grid.contains_point(inside, coords="grid"))  # periodic θ1; ends included
    beyond = np.array([[lo1, lo2 - 0.1], [lo1, hi2 + 0.1], [np.nan, lo2]])
    expected = [grid.periodic[1], grid.periodic[1], False]
    np.testing.assert_array_equal(grid.contains_point(beyond, coords="grid"), expected)
    cells = np.array([[0.5, 0.5], [grid.shape[0] + 3.0, grid.shape[1] - 0.5]])
    assert np.all(grid.contains_point(cells, coords="cell"))
    # Cartesian points: on the surface within rtol × size
    rng = np.random.default_rng(2)
    params = np.stack([rng.uniform(lo1, hi1, 50), rng.uniform(lo2, hi2, 50)], axis=-1)
    on = grid.transform(params, "grid", "cartesian")
    normal = np.moveaxis(grid.geometry.normal(params[:, 0], params[:, 1]), 0, -1)
    size = float(np.linalg.norm(on.max(axis=0) - on.min(axis=0)))
    assert np.all(grid.contains_point(on))
    assert np.all(grid.contains_point(on + 1e-9 * size * normal))
    assert not np.any(grid.contains_point(on + 1e-3 * size * normal))
    assert np.all(grid.contains_point(on + 1e-3 * size * normal, rtol=1e-2))
    assert not grid.contains_point(np.array([np.nan, 0.0, 0.0]))
    assert grid.contains_point(on[:3].reshape(3, 1, 3)).shape == (3, 1)


def check_get_line_data(grid, tmp_path):
    t1, t2 = grid.coordinate_arrays
    profile, wave = np.cos(t2 / 2) ** 2, np.sin(t2) ** 2 * np.cos(3 * t1)
    if _kind(grid) == "plane":
        profile, wave = np.cos(2 * np.pi * t2 / LY) ** 2, np.cos(2 * np.pi * 3 * t1 / LX)
    field = pde.ScalarField(grid, profile + wave, label="u")
    line = field.get_line_data()  # the average over θ1 as a function of θ2
    np.testing.assert_array_equal(line["data_x"], grid.axes_coords[1])
    np.testing.assert_allclose(line["data_y"], profile[0], atol=1e-12)
    assert line["label_x"] == grid.axes[1] and line["extent_x"] == grid.axes_bounds[1]
    assert "u" in line["label_y"]
    cut = grid.get_line_data(field.data, extract=f"cut_{grid.axes[1]}")
    np.testing.assert_array_equal(cut["data_y"], field.data[grid.shape[0] // 2])
    cut0 = grid.get_line_data(field.data, extract="cut_0")
    np.testing.assert_array_equal(cut0["data_y"], field.data[:, grid.shape[1] // 2])
    # the area-weighted average over θ2 as a function of θ1
    project = grid.get_line_data(field.data, extract=f"project_{grid.axes[0]}")
    volumes = grid.cell_volumes
    expected = (field.data * volumes).sum(axis=1) / volumes.sum(axis=1)
    np.testing.assert_allclose(project["data_y"], expected)
    assert np.sum(project["data_y"] * volumes.sum(axis=1)) == pytest.approx(field.integral)
    field.plot(kind="line", action="none")
    with pytest.raises(ValueError, match="extract"):
        grid.get_line_data(field.data, extract="diagonal")


def check_cell_coords(grid, tmp_path):
    coords = grid.cell_coords
    assert coords.shape == (*grid.shape, 2)
    for axis in range(2):
        (lo, hi), n = grid.axes_bounds[axis], grid.shape[axis]
        centres = lo + (np.arange(n) + 0.5) * (hi - lo) / n
        np.testing.assert_allclose(np.moveaxis(coords[..., axis], axis, 0)[:, 0], centres)
    assert np.all(grid.contains_point(coords, coords="grid"))


def check_cell_volumes(grid, tmp_path):
    volumes = grid.cell_volumes
    assert volumes.shape == grid.shape and np.all(volumes > 0)
    assert volumes.sum() == pytest.approx(exact(grid)["area"], rel=_tolerance(grid, 1e-12, 1e-6))
    # the area element: small cells next to a sphere's poles; the torus' outer equator
    # (θ2 = 0) has cells (R1 + R2)/(R1 − R2) times as big as the inner one (θ2 = π)
    middle = grid.shape[1] // 2
    if _kind(grid) == "sphere":
        # about the ratio of the cells' areas, sin(π/32)/(1 − cos(π/32)) = 20.4 (quadrature
        # weights: Fejér's rule, fd volumes fitted at the poles)
        assert 18 < volumes[0, middle] / volumes[0, 0] < 25
    elif _kind(grid) == "torus":
        ratio = volumes[0, 0] / volumes[0, middle]
        assert ratio == pytest.approx(
            (R1 + R2 * np.cos(np.pi / 32)) / (R1 - R2 * np.cos(np.pi / 32))
        )


def check_volume(grid, tmp_path):
    assert grid.volume == pytest.approx(exact(grid)["area"], rel=_tolerance(grid, 1e-12, 1e-6))


def check_state(grid, tmp_path):
    state = json.loads(grid.state_serialized)
    assert state["class"] == "SurfaceGrid" and state["geometry"] == grid.geometry.description
    again = GridBase.from_state(grid.state_serialized)
    assert again == grid and again is not grid
    assert type(again.geometry) is type(grid.geometry)
    np.testing.assert_array_equal(again.cell_volumes, grid.cell_volumes)


def check_pickle(grid, tmp_path):
    field = _field(grid)
    again = pickle.loads(pickle.dumps(field))
    assert again.grid == grid and again.label == "u"
    np.testing.assert_array_equal(again.data, field.data)
    np.testing.assert_allclose(again.laplace(None).data, field.laplace(None).data, atol=1e-12)
    assert pickle.loads(pickle.dumps(grid)) == grid


def check_transform(grid, tmp_path):
    """grid ↔ cell ↔ Cartesian (R³); Cartesian points project on their foot point."""
    rng = np.random.default_rng(4)
    points = np.array([grid.get_random_point(coords="grid", rng=rng) for _ in range(40)])
    cartesian = grid.transform(points, "grid", "cartesian")
    np.testing.assert_allclose(cartesian, np.moveaxis(grid.geometry.embedding(*points.T), 0, -1))
    back = grid.transform(cartesian, "cartesian", "grid")
    again = grid.transform(back, "grid", "cartesian")
    size = float(np.max(np.abs(cartesian)))
    np.testing.assert_allclose(again, cartesian, atol=1e-12 * size)
    cell = grid.transform(cartesian, "cartesian", "cell")
    np.testing.assert_allclose(grid.transform(cell, "cell", "grid"), back, atol=1e-12)
    normal = np.moveaxis(grid.geometry.normal(*points.T), 0, -1)
    lifted = cartesian + 0.1 * normal  # off the surface: back to the same foot point
    np.testing.assert_allclose(
        grid.transform(grid.transform(lifted, "cartesian", "grid"), "grid", "cartesian"),
        cartesian,
        atol=1e-9 * size,
    )


CALLS = {
    # name: (check, what it asserts)
    "field.laplace": (check_laplace, "Laplace–Beltrami Δu against the exact one"),
    "field.gradient": (check_gradient, "surface gradient, orthonormal frame"),
    "vector.divergence": (check_divergence, "∇·(∇u) of the exact gradient = Δu"),
    "field.integral": (check_integral, "∫ u dω"),
    "field.average": (check_average, "∫ u dω / area"),
    "field.interpolate": (check_interpolate, "multilinear in (θ1, θ2), second order"),
    "field.get_image_data/plot": (check_image_data_and_plot, "the (θ1, θ2) rectangle"),
    "field.copy": (check_copy, "equal and independent"),
    "field.to_file": (check_to_file, "HDF5 dataset with the grid's state (h5py)"),
    "FieldBase.from_file": (check_from_file, "read back equal (h5py)"),
    "pde.FileStorage": (check_file_storage, "a DiffusionPDE run read back (h5py)"),
    "field.smooth": (check_smooth, "heat kernel exp(σ²Δ/2) in the grid's basis"),
    "ScalarField.random_normal": (check_random_normal, "moments; physical scaling by V"),
    "SurfaceScalarField.from_expression": (check_from_expression, "the whitelist parser"),
    "grid.get_random_point": (check_get_random_point, "uniform over the area"),
    "grid.contains_point": (check_contains_point, "domain; R³ points on the surface"),
    "grid.get_line_data": (check_get_line_data, "cut or area-weighted average"),
    "grid.cell_coords": (check_cell_coords, "cell centres"),
    "grid.cell_volumes": (check_cell_volumes, "areas summing to the surface's"),
    "grid.volume": (check_volume, "the surface area"),
    "grid.state/from_state": (check_state, "JSON round trip through the registry"),
    "pickle": (check_pickle, "field and grid round trip"),
    "grid.transform": (check_transform, "grid ↔ cell ↔ R³, foot points"),
}


@pytest.mark.parametrize("grid_name", sorted(GRIDS))
@pytest.mark.parametrize("call", list(CALLS))
def test_pypde_call_on_surface_grid(call, grid_name, tmp_path):
    check, _ = CALLS[call]
    check(_grid(grid_name), tmp_path)


def test_smooth_falls_back_to_the_matrix_exponential_and_to_finite_volumes():
    """Where a family has no eigenbasis of Δ (a surface without θ1-mode blocks), an fd grid
    applies expm_multiply of its sparse Laplacian, and a spectral grid the fd family's
    heat kernel on the same cells: the same exp(tΔ) wherever both exist."""
    grid = geometries.SurfaceOfRevolution("sin(theta2)", "2*cos(theta2)").make_grid((32, 16), "fd")
    u = SurfaceScalarField.random_normal(grid, rng=np.random.default_rng(0))
    reference = expm_multiply(0.18 * grid.operators.laplace_matrix(), u.data.ravel())
    np.testing.assert_allclose(u.smooth(0.6).data.ravel(), reference, atol=1e-10)
    grid.operators._heat["basis"] = None  # as for a surface without θ1-mode blocks
    np.testing.assert_allclose(u.smooth(0.6).data.ravel(), reference, atol=1e-12)

    torus = geometries.Torus(R1, R2)
    spectral, fd = torus.make_grid((32, 16)), torus.make_grid((32, 16), "fd")
    u = SurfaceScalarField.random_normal(spectral, rng=np.random.default_rng(1))
    spectral.operators._heat["basis"] = None  # the Fourier family has no matrix either
    reference = expm_multiply(0.18 * fd.operators.laplace_matrix(), u.data.ravel())
    np.testing.assert_allclose(u.smooth(0.6).data.ravel(), reference, atol=1e-10)


def test_other_grids_keep_pypde_smoothing():
    grid = pde.UnitGrid([16], periodic=True)
    field = pde.ScalarField(grid, np.cos(2 * np.pi * grid.axes_coords[0] / 16))
    from scipy import ndimage

    expected = ndimage.gaussian_filter1d(field.data, 1.5, mode="wrap")
    np.testing.assert_allclose(field.smooth(1.5).data, expected)
