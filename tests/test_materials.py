"""Mesh files through trimesh scenes: graph transforms, stored normals, OBJ/glTF materials mapped to
Blinn-Phong, base-colour textures, the TOML override rule, --fit, and the shipped materials scene."""
import math

import numpy as np
import pytest
import trimesh
from PIL import Image
from trimesh.transformations import rotation_matrix, translation_matrix
from trimesh.visual.material import PBRMaterial

from helpers import SCENES, write_scene
from hrtgl.cameras import CameraArray
from hrtgl.rig import resolve_rig
from hrtgl.errors import HrtglError
from hrtgl.materials import mtl_to_blinn_phong, pbr_to_blinn_phong, shininess_from_roughness
from hrtgl.meshes import build_mesh
from hrtgl.metrics import psnr_per_view
from hrtgl.renderer import Renderer
from hrtgl.scene import MAX_SHININESS, load_scene

SCENE_HEAD = """
[camera]
position = [0.0, 0.0, 4.0]
target = [0.0, 0.0, 0.0]
fov_y = 40.0
near = 0.5
far = 20.0

[[lights]]
position = [0.0, 0.0, 4.0]
color = [0.5, 0.5, 0.5]
ambient = 1.0
"""


def test_pbr_mapping():
    m = pbr_to_blinn_phong((0.8, 0.4, 0.2), metallic=0.25, roughness=0.5)
    assert np.allclose(m.diffuse, np.multiply((0.8, 0.4, 0.2), 0.75))
    assert np.allclose(m.specular, 0.04 * 0.75 + np.multiply((0.8, 0.4, 0.2), 0.25))
    assert math.isclose(m.shininess, 2 / 0.25 ** 2 - 2)                      # alpha = r^2 = 0.25 -> 30
    assert shininess_from_roughness(1.0) == 0.0                              # widest lobe: no specular term
    assert shininess_from_roughness(0.0) == MAX_SHININESS                    # clamped
    assert shininess_from_roughness(0.999999) == 0.0                         # under MIN_SHININESS -> 0
    metal = pbr_to_blinn_phong((1.0, 0.77, 0.34), metallic=None, roughness=None)   # glTF defaults: 1, 1
    assert metal.diffuse == (0.0, 0.0, 0.0) and np.allclose(metal.specular, (1.0, 0.77, 0.34))
    m = mtl_to_blinn_phong((0.8, 0.1, 0.1), (0.5, 0.5, 0.5), 64.0)
    assert (m.diffuse, m.specular, m.shininess) == ((0.8, 0.1, 0.1), (0.5, 0.5, 0.5), 64.0)
    assert mtl_to_blinn_phong((1, 1, 1), (1, 1, 1), 1e9).shininess == MAX_SHININESS


def pbr(base, metallic, roughness, texture=None):
    return PBRMaterial(baseColorFactor=[*base, 1.0], metallicFactor=metallic, roughnessFactor=roughness,
                       baseColorTexture=texture)


def two_node_glb(path):
    """A quad with tilted stored normals under a nested parent node, and a metal sphere: two PBR
    materials."""
    quad = trimesh.Trimesh([[-1, -1, 0], [1, -1, 0], [1, 1, 0], [-1, 1, 0]], [[0, 1, 2], [0, 2, 3]], process=False)
    tilted = np.tile(np.array([[0.0, 0.6, 0.8]]), (4, 1))
    quad.vertex_normals = tilted
    quad.visual = trimesh.visual.TextureVisuals(material=pbr((0.2, 0.6, 1.0), 0.0, 0.5))
    ball = trimesh.creation.icosphere(subdivisions=1, radius=0.5)
    ball.visual = trimesh.visual.TextureVisuals(material=pbr((1.0, 0.5, 0.25), 1.0, 0.25))
    scene = trimesh.Scene()
    parent = translation_matrix([0.0, 0.0, -1.0]) @ rotation_matrix(np.radians(30), [0, 1, 0])
    scene.graph.update(frame_to="parent", frame_from=scene.graph.base_frame, matrix=parent)
    scene.add_geometry(quad, node_name="quad", geom_name="quad", parent_node_name="parent",
                       transform=translation_matrix([0.5, 0.0, 0.0]))
    scene.add_geometry(ball, node_name="ball", geom_name="ball", transform=translation_matrix([0.0, 1.0, 0.0]))
    path.write_bytes(trimesh.exchange.gltf.export_glb(scene, include_normals=True))
    return parent @ translation_matrix([0.5, 0.0, 0.0]), tilted


def test_gltf_graph_normals_materials(tmp_path):
    world, tilted = two_node_glb(tmp_path / "two.glb")
    scene = load_scene(write_scene(tmp_path, SCENE_HEAD + '[[objects]]\nmesh = "two.glb"\n'))
    mesh = build_mesh(scene.objects[0])
    assert len(mesh.parts) == 2
    by_count = {p.count: p for p in mesh.parts}
    quad, ball = by_count[2], by_count[80]
    # graph transforms (column-vector, nested parent) applied to the positions
    corners = np.array([[-1, -1, 0], [1, -1, 0], [1, 1, 0], [-1, 1, 0]], float)
    expect = corners @ world[:3, :3].T + world[:3, 3]
    got = mesh.positions[mesh.indices[quad.first:quad.first + 2].ravel()]
    assert all(np.abs(expect - p).sum(1).min() < 1e-5 for p in got)
    # stored normals kept (rotated by the node), not the face normal
    n = mesh.normals[mesh.indices[quad.first:quad.first + 2].ravel()]
    assert np.allclose(n, tilted[0] @ world[:3, :3].T, atol=1e-5)
    # PBR factors mapped (trimesh keeps factors as 8-bit)
    assert np.allclose(quad.material.diffuse, (0.2, 0.6, 1.0), atol=1 / 255)
    assert np.allclose(quad.material.specular, 0.04) and math.isclose(quad.material.shininess, 30.0)
    assert ball.material.diffuse == (0.0, 0.0, 0.0) and np.allclose(ball.material.specular, (1, 0.5, 0.25),
                                                                    atol=1 / 255)
    assert math.isclose(ball.material.shininess, 2 / 0.0625 ** 2 - 2)


def test_obj_mtl_and_computed_normals(tmp_path):
    (tmp_path / "a.mtl").write_text("newmtl red\nKd 0.8 0.1 0.1\nKs 0.5 0.5 0.5\nNs 64\n"
                                    "newmtl blue\nKd 0.1 0.1 0.8\nKs 0 0 0\nNs 0\n")
    (tmp_path / "a.obj").write_text("mtllib a.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\n"
                                    "usemtl red\nf 1 2 3\nusemtl blue\nf 2 4 3\n")
    scene = load_scene(write_scene(tmp_path, SCENE_HEAD + '[[objects]]\nmesh = "a.obj"\n'))
    mesh = build_mesh(scene.objects[0])
    mats = sorted((p.material for p in mesh.parts), key=lambda m: m.shininess)
    assert np.allclose(mats[1].diffuse, (0.8, 0.1, 0.1), atol=1 / 255) and mats[1].shininess == 64.0
    assert np.allclose(mats[1].specular, 0.5, atol=1 / 255)
    assert np.allclose(mats[0].diffuse, (0.1, 0.1, 0.8), atol=1 / 255) and mats[0].shininess == 0.0
    assert np.allclose(mesh.normals, [0, 0, 1], atol=1e-6)          # none stored: computed from the faces


def textured_quad_glb(path):
    """A 2x2 quad facing +z whose texture's quadrants are red (top-left), green (top-right),
    blue (bottom-left), white (bottom-right); trimesh UVs, v up."""
    img = np.zeros((2, 2, 3), np.uint8)
    img[0, 0], img[0, 1], img[1, 0], img[1, 1] = (255, 0, 0), (0, 255, 0), (0, 0, 255), (255, 255, 255)
    texture = Image.fromarray(img).resize((64, 64), Image.NEAREST)
    quad = trimesh.Trimesh([[-1, -1, 0], [1, -1, 0], [1, 1, 0], [-1, 1, 0]], [[0, 1, 2], [0, 2, 3]], process=False)
    quad.visual = trimesh.visual.TextureVisuals(uv=[[0, 0], [1, 0], [1, 1], [0, 1]],
                                                material=pbr((1.0, 1.0, 1.0), 0.0, 1.0, texture))
    path.write_bytes(trimesh.exchange.gltf.export_glb(trimesh.Scene(quad), include_normals=True))


QUADRANTS = {"top-left": (255, 0, 0), "top-right": (0, 255, 0), "bottom-left": (0, 0, 255),
             "bottom-right": (255, 255, 255)}


def quadrant_colors(image):
    """Mean colour at the centre of each quadrant of the quad as the centre view shows it."""
    h, w = image.shape[:2]
    at = {"top-left": (0.38, 0.38), "top-right": (0.38, 0.62), "bottom-left": (0.62, 0.38),
          "bottom-right": (0.62, 0.62)}
    return {k: image[int(y * h) - 2:int(y * h) + 2, int(x * w) - 2:int(x * w) + 2].reshape(-1, 3).mean(0)
            for k, (y, x) in at.items()}


def test_texture_into_gbuffer_and_ecvir(ctx, tmp_path, small_display):
    textured_quad_glb(tmp_path / "quad.glb")
    scene = load_scene(write_scene(tmp_path, SCENE_HEAD + '[[objects]]\nmesh = "quad.glb"\n'))
    with Renderer(scene, small_display, ctx=ctx, views=3, refs=3, viewing_angle=2.0) as r:
        assert r.geometry.textured
        truth = r.views(0, method="ecvir")
        hrt = r.views(0)
        diffuse = r.gbuffers()["diffuse"][1]                       # centre reference, rows top-down
    for name, got in quadrant_colors(np.rint(diffuse * 255)).items():
        assert np.abs(got - QUADRANTS[name]).max() <= 1, (name, got)    # the texel itself, kd = 1
    for image in (truth[1], hrt[1]):
        for name, got in quadrant_colors(image.astype(float)).items():
            want = np.asarray(QUADRANTS[name], float)
            assert np.all(got[want > 0] > 200) and np.all(got[want == 0] < 30), (name, got)
    assert psnr_per_view(hrt, truth).min() > 30


def test_toml_material_overrides_file(ctx, tmp_path, small_display):
    textured_quad_glb(tmp_path / "quad.glb")
    text = SCENE_HEAD + '[[objects]]\nmesh = "quad.glb"\n[objects.material]\ndiffuse = [0.5, 0.5, 0.5]\n'
    scene = load_scene(write_scene(tmp_path, text))
    assert scene.objects[0].material_given
    with Renderer(scene, small_display, ctx=ctx, views=1, refs=1) as r:
        assert not r.geometry.textured
        view = r.views(0, method="ecvir")[0].astype(float)
    for got in quadrant_colors(view).values():
        assert np.ptp(got) < 2 and 100 < got[0] < 250             # grey everywhere: no texture, no file colour


def test_fit(tmp_path, small_display, knot):
    from hrtgl.fit import bounding_sphere, fit_scene
    fitted, fit = fit_scene(knot, small_display, views=8)
    meshes = [build_mesh(o) for o in fitted.objects]
    center, radius = bounding_sphere(fitted, meshes)
    cam = fitted.camera
    forward = np.subtract(cam.target, cam.position) / np.linalg.norm(np.subtract(cam.target, cam.position))
    depth = float(forward @ (center - np.asarray(cam.position)))
    assert math.isclose(depth, fit.zero_parallax, rel_tol=1e-9) and math.isclose(radius, fit.radius, rel_tol=1e-9)
    rig = resolve_rig(fitted, small_display, views=8)
    assert rig.zero_parallax == fit.zero_parallax                   # d_h at the centre, via the scene's [rig]
    # the sphere touches the near end of the comfortable range: there the disparity between
    # neighbouring views is exactly one pixel
    cams = CameraArray(cam, rig)
    near = depth - radius
    assert math.isclose(abs(cams.disparity_px(near, rig.spacing)), 1.0, rel_tol=1e-9)
    assert abs(cams.disparity_px(depth + radius, rig.spacing)) < 1.0
    with pytest.raises(HrtglError, match="give either --fit or --zero-parallax"):
        fit_scene(knot, small_display, zero_parallax=5.0)


def test_materials_scene_hrt_vs_ecvir(ctx, small_display):
    """The shipped glTF scene of several materials through HRT: PSNR floor against ECVIR."""
    scene = load_scene(SCENES / "materials.toml")
    with Renderer(scene, small_display, ctx=ctx, views=8) as r:
        mesh = r.geometry.meshes[0]
        assert len(mesh.parts) == 6 and len(mesh.textures) == 2 and r.geometry.textured
        hrt = r.views(0)
        stats = r.dense_stats()
        truth = r.views(0, method="ecvir")
    psnr = psnr_per_view(hrt, truth)
    assert stats["unfilled"] == 0
    assert psnr[[0, 7]].min() > 45            # the reference views (0, 2, 5, 7 of 8)
    assert psnr.mean() > 33.0, psnr
