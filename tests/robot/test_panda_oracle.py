"""Our Panda against Pinocchio (`pin`), loaded from the URDF problems/panda.toml was imported from:
every link frame, the imported spheres, and the sphere rule against the URDF's collision shapes."""

import numpy as np
import pytest

from aros_bench import problems_dir
from aros_bench.robot.kinematics import posture
from aros_bench.robot.robot_file import load_robot
from aros_bench.robot.urdf_source import resolve_urdf

pin = pytest.importorskip("pinocchio")
COUNT = 1000
MM_TOL, ROTATION_TOL = 1e-9, 1e-12


@pytest.fixture(scope="module")
def panda():
    return load_robot(problems_dir() / "panda.toml")


@pytest.fixture(scope="module")
def oracle(panda):
    """Pinocchio's model, its collision geometry and, per posture, the world pose of every frame."""
    path, _ = resolve_urdf(dict(panda.provenance)["file"])
    model = pin.buildModelFromUrdf(str(path))
    geometry = pin.buildGeomFromUrdf(model, str(path), pin.GeometryType.COLLISION)
    rng = np.random.default_rng(2026)
    thetas = rng.uniform(panda.theta_min_rad, panda.theta_max_rad, size=(COUNT, panda.n_joints))
    names = [j.name for j in panda.moving] + [f.name for f in panda.hand.fingers]
    data, geometry_data = model.createData(), geometry.createData()
    frames, shapes = [], []
    for theta in thetas:
        q = pin.neutral(model)
        for name, value in zip(names, [*theta[:-1], *[theta[-1]] * len(panda.hand.fingers)], strict=True):
            scale = 1e-3 if name.startswith("panda_finger") else 1.0  # the fingers' travel: mm → m
            q[model.idx_qs[model.getJointId(name)]] = value * scale
        pin.forwardKinematics(model, data, q)
        pin.updateFramePlacements(model, data)
        pin.updateGeometryPlacements(model, data, geometry, geometry_data)
        frames.append({f.name: data.oMf[i].copy() for i, f in enumerate(model.frames) if f.type == pin.BODY})
        shapes.append([(o, geometry_data.oMg[i].copy()) for i, o in enumerate(geometry.geometryObjects)])
    return model, thetas, frames, shapes


def test_every_link_frame_matches_pinocchio_at_1000_postures(panda, oracle):
    _, thetas, frames, _ = oracle
    ours = posture(panda, list(thetas.T))
    assert set(ours.links) == set(frames[0])  # the base, the chain, the hand and both fingers
    for link, frame in ours.links.items():
        R = np.array([[np.broadcast_to(v, COUNT) for v in row] for row in frame.R], dtype=float)
        p = np.array([np.broadcast_to(v, COUNT) for v in frame.p], dtype=float)
        theirs_R = np.array([f[link].rotation for f in frames])  # COUNT × 3 × 3
        theirs_p = np.array([f[link].translation for f in frames]) * 1000.0
        np.testing.assert_allclose(np.moveaxis(R, -1, 0), theirs_R, rtol=0, atol=ROTATION_TOL, err_msg=link)
        np.testing.assert_allclose(p.T, theirs_p, rtol=0, atol=MM_TOL, err_msg=link)


def test_imported_sphere_centres_match_pinocchio(panda, oracle):
    _, thetas, frames, _ = oracle
    ours = posture(panda, list(thetas.T))
    specs = [*panda.arm_spheres, *panda.finger_spheres]
    assert len(specs) == len(ours.spheres) == panda.n_spheres
    for spec, (centre, radius) in zip(specs, ours.spheres, strict=True):
        theirs = np.array([f[spec.link].act(np.array(spec.centre_mm) / 1000.0) for f in frames]) * 1000.0
        ours_c = np.array([np.broadcast_to(v, COUNT) for v in centre], dtype=float).T
        np.testing.assert_allclose(ours_c, theirs, rtol=0, atol=MM_TOL)
        assert radius == spec.radius_mm


def test_spheres_cover_every_collision_shape_of_the_urdf(panda, oracle):
    """Pinocchio's collision shapes (coal spheres and cylinders), placed by Pinocchio: every point of
    each lies inside one of our spheres of its link, placed by our kinematics."""
    model, thetas, _, shapes = oracle
    rng = np.random.default_rng(5)
    k = 17
    ours = posture(panda, list(thetas[k]))
    specs = [*panda.arm_spheres, *panda.finger_spheres]
    links = np.array([s.link for s in specs])
    static = [(ours.links[s.link].apply(s.centre_mm), s.radius_mm) for s in panda.static_spheres]
    links = np.array([*links, *(s.link for s in panda.static_spheres)])  # the base's, which no joint moves
    centres = np.array([c for c, _ in [*ours.spheres, *static]], dtype=float)
    radii = np.array([r for _, r in [*ours.spheres, *static]])
    for shape, placed in shapes[k]:
        link = model.frames[shape.parentFrame].name
        kind = type(shape.geometry).__name__
        if kind == "Sphere":
            local = rng.normal(size=(200, 3))
            local *= shape.geometry.radius / np.linalg.norm(local, axis=1, keepdims=True)
        else:
            assert kind == "Cylinder"
            angle = rng.uniform(0, 2 * np.pi, 200)
            rho = shape.geometry.radius * np.sqrt(rng.uniform(0, 1, 200))
            rho[:50] = shape.geometry.radius  # the mantle, where a row of spheres is thinnest
            z = rng.uniform(-shape.geometry.halfLength, shape.geometry.halfLength, 200)
            local = np.stack([rho * np.cos(angle), rho * np.sin(angle), z], axis=1)
        world = np.array([placed.act(v) for v in local]) * 1000.0
        mine = links == link
        gaps = np.linalg.norm(world[:, None, :] - centres[None, mine], axis=2) - radii[None, mine]
        assert np.all(gaps.min(axis=1) <= 1e-9), (link, kind)
