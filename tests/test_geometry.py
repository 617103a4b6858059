from __future__ import annotations

import itertools
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

import powercube_snac as ps
from powercube_snac.robots.dh import DHLink
from powercube_snac.robots.geometry import MODULE_SIDE_BASE, MODULE_SIDE_WRIST, module_side
from powercube_snac.robots.powercube import POWERCUBE_DH

URDF = Path(__file__).parents[1] / "urdf" / "powercube.urdf"


@pytest.fixture(scope="module")
def full_model() -> pin.Model:
    return pin.buildModelFromXML(ps.powercube_urdf())


def test_committed_urdf_is_the_generated_one() -> None:
    assert URDF.read_text(encoding="utf-8") == ps.powercube_urdf()


def test_every_link_has_a_mass_and_a_physical_inertia(full_model: pin.Model) -> None:
    for joint in range(1, full_model.njoints):
        inertia = full_model.inertias[joint]
        eigen = np.linalg.eigvalsh(inertia.inertia)
        assert inertia.mass > 0.3, full_model.names[joint]
        assert eigen.min() > 0.0
        # The principal moments of a real body obey the triangle inequality.
        assert eigen[0] + eigen[1] >= eigen[2] - 1e-12
    total = sum(full_model.inertias[j].mass for j in range(1, full_model.njoints))
    # Plausibility bounds for a 1.3 m arm of 70-110 mm modules (the model gives 9.9 kg).
    assert 5.0 < total < 20.0


@pytest.mark.parametrize("kind", [pin.GeometryType.VISUAL, pin.GeometryType.COLLISION])
def test_a_cube_per_joint_and_a_tube_per_offset(full_model: pin.Model, kind: pin.GeometryType) -> None:
    geometry = pin.buildGeomFromUrdfString(full_model, ps.powercube_urdf(), kind)
    shapes: dict[str, list[object]] = {}
    for obj in geometry.geometryObjects:
        shapes.setdefault(str(full_model.frames[obj.parentFrame].name), []).append(obj)
    for i, row in enumerate(POWERCUBE_DH, start=1):
        cube, *tube = shapes[f"link{i}"]
        np.testing.assert_allclose(2.0 * cube.geometry.halfSide, module_side(i - 1, 7))
        np.testing.assert_allclose(cube.placement.translation, 0.0)
        # Rows with d > 0 get a tube from the joint to the next one: joints 1, 3, 5 and 7 (the tool).
        assert len(tube) == (row.d > 0)
        if tube:
            assert 2.0 * tube[0].geometry.halfLength == pytest.approx(row.d)
            np.testing.assert_allclose(tube[0].placement.translation, [0.0, 0.0, row.d / 2.0], atol=1e-12)


def test_module_sides_shrink_from_base_to_wrist() -> None:
    sides = [module_side(i, 7) for i in range(7)]
    assert sides[0] == MODULE_SIDE_BASE and sides[-1] == pytest.approx(MODULE_SIDE_WRIST)
    assert all(a > b for a, b in itertools.pairwise(sides))


def test_tube_along_a_slanted_offset_points_at_the_next_joint() -> None:
    links = (DHLink(alpha=0.0, a=0.3, d=0.4, lower=-1.0, upper=1.0, velocity=1.0),) * 2
    from powercube_snac.robots.urdf import dh_urdf, urdf_string

    xml = urdf_string(dh_urdf(links, name="slanted"))
    model = pin.buildModelFromXML(xml)
    geometry = pin.buildGeomFromUrdfString(model, xml, pin.GeometryType.VISUAL)
    tube = next(obj for obj in geometry.geometryObjects if obj.name == "link1_1")
    axis = tube.placement.rotation[:, 2]
    np.testing.assert_allclose(axis, [0.6, 0.0, 0.8], atol=1e-12)
    assert 2.0 * tube.geometry.halfLength == pytest.approx(0.5)


def test_mujoco_loads_the_urdf() -> None:
    mujoco = pytest.importorskip("mujoco")
    model = mujoco.MjModel.from_xml_path(str(URDF))
    assert model.njnt == 7
    assert (model.body_mass[1:] > 0.3).all()
