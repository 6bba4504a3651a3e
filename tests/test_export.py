"""``sandbox export --vtk`` (sandbox.export): the VTK files of a run read back with meshio
on planes, spheres, tori and surfaces of revolution (the points are the grid's points of
the surface in 3-D, the cells the quadrilaterals between neighbours, u the file's u at
every frame), the .pvd series, and the refusals."""

from __future__ import annotations

import xml.etree.ElementTree as ET

import meshio
import numpy as np
import pytest
import xarray as xr
from test_plotting import LX, LY, R1, R2, RS, SCENES, R, make_result

from sandbox import cli
from sandbox.export import export_vtk


@pytest.fixture(scope="module")
def results(tmp_path_factory):
    folder = tmp_path_factory.mktemp("runs")
    return {name: make_result(folder, name) for name in SCENES}


def _embedding(name: str, t1, t2) -> np.ndarray:
    """The surface's points by its formula (not the geometry's code), shape (n, 3)."""
    if name == "sphere":
        xyz = R * np.sin(t2) * np.cos(t1), R * np.sin(t2) * np.sin(t1), R * np.cos(t2)
    elif name == "torus":
        rho = R1 + R2 * np.cos(t2)
        xyz = rho * np.cos(t1), rho * np.sin(t1), R2 * np.sin(t2)
    elif name == "revolution":
        r = RS * np.sin(t2)
        xyz = r * np.cos(t1), r * np.sin(t1), 1.5 * RS * np.cos(t2)
    else:
        xyz = t1, t2, 0 * t1
    return np.stack([np.ravel(c) for c in np.broadcast_arrays(*xyz)], axis=-1)


# (closed along θ1, closed along θ2, poles): the cells the mesh must have
TOPOLOGY = {
    "sphere": (True, False, True),
    "revolution": (True, False, True),
    "torus": (True, True, False),
    "plane": (False, False, False),  # a period of the plane, not a closed surface
}


@pytest.mark.parametrize("name", sorted(SCENES))
def test_every_frame_reads_back_as_the_surface_with_u(results, tmp_path, name, capsys):
    out = tmp_path / "vtk"
    assert cli.main(["export", "--vtk", str(results[name]), "-o", str(out)]) == 0
    assert f"and 3 frames in {out}" in capsys.readouterr().out
    with xr.open_dataset(results[name]) as ds:
        axes = list(ds["u"].dims[1:])
        t1, t2 = np.meshgrid(ds[axes[0]].values, ds[axes[1]].values, indexing="ij")
        u = ds["u"].values
        times = ds["time"].values
    n1, n2 = t1.shape
    root = ET.parse(out / f"{name}.pvd").getroot()
    sets = root.findall("./Collection/DataSet")
    assert [float(s.get("timestep")) for s in sets] == times.tolist()
    files = [out / s.get("file") for s in sets]
    assert [f.name for f in files] == [f"{name}_{k:04d}.vtu" for k in range(3)]
    closed1, closed2, poles = TOPOLOGY[name]
    index = np.arange(n1 * n2).reshape(n1, n2)
    for k, path in enumerate(files):
        mesh = meshio.read(path)
        np.testing.assert_allclose(mesh.points, _embedding(name, t1, t2), atol=1e-12)
        np.testing.assert_array_equal(mesh.point_data["u"], u[k].ravel())
        cells = {block.type: block.data for block in mesh.cells}
        assert set(cells) == ({"quad", "triangle"} if poles else {"quad"})
        quads = cells["quad"]
        assert len(quads) == (n1 if closed1 else n1 - 1) * (n2 if closed2 else n2 - 1)
        # every quadrilateral joins (i, j), (i+1, j), (i+1, j+1), (i, j+1), modulo the seams
        i, j = np.divmod(quads[:, 0], n2)
        expected = np.stack(
            [index[i, j], index[(i + 1) % n1, j], index[(i + 1) % n1, (j + 1) % n2]], axis=-1
        )
        np.testing.assert_array_equal(quads[:, :3], expected)
        np.testing.assert_array_equal(quads[:, 3], index[i, (j + 1) % n2])
        if poles:  # a fan over each pole from the points of the nearest ring
            fans = cells["triangle"]
            assert len(fans) == 2 * (n1 - 2)
            rings = set(index[:, 0]) | set(index[:, -1])
            assert set(fans.ravel()) == rings
        normals = mesh.point_data["Normals"]
        np.testing.assert_allclose(np.linalg.norm(normals, axis=1), 1.0)
        if name == "sphere":
            np.testing.assert_allclose(normals, mesh.points / R, atol=1e-12)  # outward
        if name != "plane":
            assert {"H", "K"} <= set(mesh.point_data)
    if name == "plane":
        assert mesh.points[:, 0].max() < LX and mesh.points[:, 1].max() < LY


def test_an_export_refuses_other_files_and_keeps_earlier_ones(results, tmp_path, capsys):
    other = tmp_path / "other.nc"
    xr.Dataset({"u": (("a", "b"), np.zeros((2, 3)))}).to_netcdf(other)
    assert cli.main(["export", "--vtk", str(other), "-o", str(tmp_path / "x")]) == 2
    err = capsys.readouterr().err
    assert "export --vtk" in err and "give the result file of sandbox run" in err
    assert not (tmp_path / "x").exists()

    out = tmp_path / "vtk"
    export_vtk(results["plane"], out)
    first = (out / "plane.pvd").read_bytes()
    (out / "plane_0001.vtu").write_bytes(b"kept")
    assert cli.main(["export", "--vtk", str(results["plane"]), "-o", str(out)]) == 2
    assert "exists (4 of the export's 4 files do); use --overwrite" in capsys.readouterr().err
    assert (out / "plane_0001.vtu").read_bytes() == b"kept"
    assert cli.main(["export", "--vtk", str(results["plane"]), "-o", str(out), "--overwrite"]) == 0
    assert meshio.read(out / "plane_0001.vtu").points.shape == (24 * 16, 3)
    assert (out / "plane.pvd").read_bytes() == first

    default = export_vtk(results["torus"])  # beside the result, <name>_vtk
    assert default["folder"] == results["torus"].with_name("torus_vtk")
    assert len(default["frames"]) == 3
