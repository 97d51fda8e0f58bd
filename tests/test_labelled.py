"""Sweeps as labelled xarray Datasets, through NetCDF and Zarr and the command line."""

import os
import subprocess
import sys

import numpy as np
import pytest

import trackpressure as tp
from trackpressure.batching import OUTPUTS

xr = pytest.importorskip("xarray")  # the [test] extra installs it: never skipped in CI

I = tp.paper_vehicle("I")
KS = np.geomspace(350, 8500, 12)
NS = np.array([0.7, 1.0, 1.3])


def test_grid_dims_coords_and_units():
    res = tp.sweep(I, k=KS[None, :], n=NS[:, None])
    ds = res.to_xarray()
    assert ds.mmp.dims == ("n", "k") and ds.sizes == {"n": 3, "k": 12}
    assert np.array_equal(ds.k.values, KS) and np.array_equal(ds.n.values, NS)
    assert np.array_equal(ds.mmp.values, res.mmp) and np.array_equal(ds.status.values, res.status)
    assert ds.mmp.attrs["units"] == "kN/m^2" and "mean maximum pressure" in ds.mmp.attrs["long_name"]
    assert ds.k.attrs["units"] == "kN/m^(n+2)"
    for name in OUTPUTS:
        assert ds[name].attrs["units"], name
    curve = ds.mmp.sel(n=1.0, method="nearest")
    assert curve.dims == ("k",) and np.array_equal(curve.values, res.mmp[1])


def test_list_of_vehicles_has_their_names_and_varied_fields_are_dims():
    res = tp.sweep([tp.paper_vehicle(v) for v in tp.PAPER_VEHICLES], k=KS, n=1.0)
    ds = res.to_xarray()
    assert ds.mmp.dims == ("track", "k")
    assert list(ds.track.values) == list(tp.PAPER_VEHICLES)
    assert float(ds.mmp.sel(track="II", k=KS[3])) == res.mmp[1, 3]
    res = tp.sweep(I, k=2000.0, n=1.0, initial_tension=np.linspace(20, 60, 5))
    ds = res.to_xarray()
    assert ds.mmp.dims == ("initial_tension",) and ds.initial_tension.attrs["units"] == "kN/m"
    terr = tp.sweep(I, terrain=[tp.terrain("dry-sand"), tp.terrain("snow")], track_width=[0.5, 0.6])
    ds = terr.to_xarray()
    assert ds.mmp.dims == ("terrain", "track_width")
    assert list(ds.terrain.values) == ["dry-sand", "snow"]


def test_netcdf_and_zarr_round_trip(tmp_path):
    pytest.importorskip("h5netcdf")
    pytest.importorskip("zarr")
    ds = tp.sweep(I, k=KS[None, :], n=NS[:, None]).to_xarray()
    nc = tmp_path / "s.nc"
    ds.to_netcdf(nc, engine="h5netcdf")
    back = xr.open_dataset(nc, engine="h5netcdf").load()
    xr.testing.assert_identical(back, ds)
    z = tmp_path / "s.zarr"
    ds.to_zarr(z, mode="w", consolidated=False)
    backz = xr.open_zarr(z, consolidated=False).load()
    for name in ds.data_vars:
        np.testing.assert_array_equal(backz[name].values, ds[name].values)
        assert backz[name].attrs == ds[name].attrs and backz[name].dims == ds[name].dims


def test_lazy_dask_dataset_matches():
    pytest.importorskip("dask")
    from trackpressure import dask as tpd

    lazy = tpd.sweep_lazy(I, k=KS[None, :], n=NS[:, None], as_dataset=True)
    assert lazy.mmp.chunks is not None
    local = tp.sweep(I, k=KS[None, :], n=NS[:, None]).to_xarray()
    assert lazy.mmp.dims == local.mmp.dims and lazy.mmp.attrs == local.mmp.attrs
    np.testing.assert_allclose(lazy.mmp.values, local.mmp.values, rtol=1e-10)


@pytest.mark.parametrize("suffix", [".nc", ".zarr"])
def test_cli_writes_netcdf_and_zarr(tmp_path, suffix):
    out = tmp_path / f"sweep{suffix}"
    r = subprocess.run(
        [sys.executable, "-m", "trackpressure", "sweep", "I", "--k", "350:8500:7:log", "--n", "0.8,1", "--out", out],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert r.returncode == 0, r.stderr
    ds = xr.open_dataset(out, engine="h5netcdf") if suffix == ".nc" else xr.open_zarr(out, consolidated=False)
    assert ds.mmp.dims == ("k", "n") and ds.sizes == {"k": 7, "n": 2}
    assert not any(name.startswith(".trackpressure-") for name in os.listdir(tmp_path))
