#!/usr/bin/env python3
"""Strata vs Mitsuba 3.9.1 (llvm_ad_rgb) at equal quality: seconds to RMSE 0.0029.

Run through scripts/bench-peers (it makes the venv and builds Strata). For each scene and each
renderer configuration, renders a ladder of spp, measures each image's RMSE against a converged
reference, fits log RMSE = a + b log t over the ladder, and reports the time at which the fit
reaches the target RMSE, with the ratio Strata/Mitsuba and peak RSS. Prints one table and
writes BENCH_DIR/bench-peers.json.

Scenes:
- cornell: the Cornell box of ../shared/docs/cornell-box.md (scenes/cornell-box for Strata, built
  here from the same numbers for Mitsuba). One reference for both renderers: Mitsuba's
  `independent` sampler (unbiased) at REF_SPP, rendered as two halves with different seeds so
  its own noise is known; the noise of the reference (var = mean((A - B)^2) / 4 per pixel) is
  subtracted from each measured squared RMSE.
- heavy: generated here for both renderers from one description: a 1,046,528-triangle OBJ sphere
  (rough gold, alpha 0.09), a 261,632-triangle OBJ sphere (rough glass, alpha 0.09), a diffuse
  floor and wall, an environment map (a sky that depends only on elevation, so the two
  renderers' longitude conventions cannot differ), and 64 small one-sided area lights whose
  radiance spans 1..40. The two renderers do not converge to the same image (Mitsuba's GGX uses
  the separable masking term, Strata the height-correlated one), so each is measured against its
  own converged reference; the references' mean difference is printed.

Timing: Strata's own "in X s" render time (scene load and BVH build excluded, printed apart);
Mitsuba's mi.render() time on a warm kernel cache (each spp rendered twice, the second timed;
the LLVM compile of the first is excluded), scene load excluded. Every render runs in its own
process; peak RSS is that process's maximum resident set (GNU time's %M).
"""

import argparse
import json
import math
import os
import re
import subprocess
import sys
import time

import numpy as np

TARGET_RMSE = 0.0029
HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.dirname(HERE)


# ---------------------------------------------------------------------------------------------
# Scene descriptions shared by both renderers
# ---------------------------------------------------------------------------------------------

CORNELL_QUADS = [  # name, v0..v3, material (../shared/docs/cornell-box.md)
    ("floor", [(-1, -1, 1), (1, -1, 1), (1, -1, -1), (-1, -1, -1)], "white"),
    ("ceiling", [(-1, 1, -1), (1, 1, -1), (1, 1, 1), (-1, 1, 1)], "white"),
    ("back", [(-1, -1, -1), (1, -1, -1), (1, 1, -1), (-1, 1, -1)], "white"),
    ("right", [(1, -1, -1), (1, -1, 1), (1, 1, 1), (1, 1, -1)], "green"),
    ("left", [(-1, -1, 1), (-1, -1, -1), (-1, 1, -1), (-1, 1, 1)], "red"),
    ("light", [(-0.23, 0.99, -0.18), (0.23, 0.99, -0.18), (0.23, 0.99, 0.2), (-0.23, 0.99, 0.2)], "light"),
]
CORNELL_ALBEDO = {"white": (0.725, 0.71, 0.68), "red": (0.63, 0.065, 0.05), "green": (0.14, 0.45, 0.091)}
CORNELL_BOXES = [  # translate, rotate_y degrees, scale
    ((0.335, -0.7, 0.38), -17.0, (0.3, 0.3, 0.3)),
    ((-0.33, -0.4, -0.28), 18.25, (0.3, 0.61, 0.3)),
]


def box_triangles(translate, degrees, scale):
    """The cube [-1, 1]^3 with outward-facing triangles, mapped by translate . rotate_y . scale."""
    a = math.radians(degrees)
    c, s = math.cos(a), math.sin(a)

    def place(p):
        x, y, z = (p[0] * scale[0], p[1] * scale[1], p[2] * scale[2])
        x, z = x * c + z * s, -x * s + z * c
        return (x + translate[0], y + translate[1], z + translate[2])

    tris = []
    for axis in range(3):
        for sign in (-1.0, 1.0):
            u, v = [(axis + 1) % 3, (axis + 2) % 3]
            corners = []
            for du, dv in ((-1, -1), (1, -1), (1, 1), (-1, 1)):
                p = [0.0, 0.0, 0.0]
                p[axis], p[u], p[v] = sign, du, dv
                corners.append(p)
            # (u, v, axis) is right-handed, so this order faces +axis; flip for -axis.
            if sign < 0:
                corners.reverse()
            w = [place(p) for p in corners]
            tris += [(w[0], w[1], w[2]), (w[0], w[2], w[3])]
    return tris


def write_obj(path, positions, faces, normals=None):
    """A triangle OBJ (1-based indices); `normals` per vertex if given."""
    if os.path.exists(path):
        return
    positions = np.asarray(positions, dtype=np.float64)
    faces = np.asarray(faces, dtype=np.int64) + 1
    tmp = path + ".tmp"
    with open(tmp, "w") as f:
        np.savetxt(f, positions, fmt="v %.7g %.7g %.7g")
        if normals is not None:
            np.savetxt(f, np.asarray(normals), fmt="vn %.7g %.7g %.7g")
            np.savetxt(f, np.repeat(faces, 2, axis=1), fmt="f %d//%d %d//%d %d//%d")
        else:
            np.savetxt(f, faces, fmt="f %d %d %d")
    os.replace(tmp, path)


def tri_soup_obj(path, tris):
    pos = [p for t in tris for p in t]
    write_obj(path, pos, np.arange(len(pos)).reshape(-1, 3))


def uv_sphere(path, center, radius, n_theta, n_phi):
    """A sphere of 2 n_phi (n_theta - 1) triangles with exact vertex normals, outward winding."""
    if os.path.exists(path):
        return 2 * n_phi * (n_theta - 1)
    theta = np.pi * np.arange(1, n_theta) / n_theta
    phi = 2 * np.pi * np.arange(n_phi) / n_phi
    st, ct = np.sin(theta)[:, None], np.cos(theta)[:, None]
    ring = np.stack([st * np.cos(phi), np.broadcast_to(ct, (n_theta - 1, n_phi)), st * np.sin(phi)], -1)
    n = np.concatenate([[[0, 1, 0]], ring.reshape(-1, 3), [[0, -1, 0]]])
    top, bottom = 0, len(n) - 1
    idx = 1 + np.arange((n_theta - 1) * n_phi).reshape(n_theta - 1, n_phi)
    nxt = np.roll(idx, -1, axis=1)
    faces = [np.stack([np.full(n_phi, top), nxt[0], idx[0]], -1)]
    a, b, c, d = idx[:-1], nxt[:-1], idx[1:], nxt[1:]
    faces.append(np.stack([a, b, d], -1).reshape(-1, 3))
    faces.append(np.stack([a, d, c], -1).reshape(-1, 3))
    faces.append(np.stack([idx[-1], nxt[-1], np.full(n_phi, bottom)], -1))
    faces = np.concatenate(faces)
    write_obj(path, n * radius + np.asarray(center), faces, n)
    return len(faces)


HEAVY_RES = (320, 240)
HEAVY_DEPTH = 8
HEAVY_GOLD = {"eta": (0.143, 0.374, 1.442), "k": (3.983, 2.385, 1.603)}


def heavy_lights():
    """64 one-sided quads facing down, 8 x 8 over the scene, radiance 1..40 in a fixed pattern."""
    lights = []
    for i in range(8):
        for j in range(8):
            x, z = -3.5 + i, -3.0 + 0.8 * j
            h = 0.08 + 0.04 * ((i * 3 + j * 5) % 4)
            level = 1.0 + 39.0 * (((i * 7 + j * 11) % 13) / 12.0) ** 2
            tint = ((1.0, 0.85, 0.7), (0.75, 0.85, 1.0), (1.0, 1.0, 1.0))[(i + j) % 3]
            y = 3.2 + 0.1 * ((i + 2 * j) % 3)
            verts = [(x - h, y, z - h), (x + h, y, z - h), (x + h, y, z + h), (x - h, y, z + h)]
            lights.append((verts, tuple(level * t for t in tint)))
    return lights


HEAVY_QUADS = [
    ("floor", [(-8, 0, 8), (8, 0, 8), (8, 0, -8), (-8, 0, -8)], (0.5, 0.5, 0.5)),
    ("wall", [(-8, 0, -4), (8, 0, -4), (8, 6, -4), (-8, 6, -4)], (0.6, 0.55, 0.5)),
]
HEAVY_CAMERA = {"from": (0, 1.6, 6.5), "to": (0, 0.9, 0), "fov": 40.0}


def sky_radiance(elevation):
    """Radiance of the environment at an elevation (radians, -pi/2..pi/2): depends on nothing else."""
    t = np.clip(np.sin(elevation), 0.0, 1.0)[..., None]
    horizon, zenith, ground = np.array([1.0, 0.9, 0.8]), np.array([0.25, 0.45, 1.0]), np.array([0.15, 0.13, 0.12])
    sky = horizon * (1 - t) ** 2 + zenith * (1 - (1 - t) ** 2)
    return np.where(np.sin(elevation)[..., None] > 0, 0.6 * sky, ground)


def build_heavy(mi, d):
    os.makedirs(d, exist_ok=True)
    tris = uv_sphere(os.path.join(d, "gold.obj"), (-1.2, 1.0, 0.0), 1.0, 512, 1024)
    tris += uv_sphere(os.path.join(d, "glass.obj"), (1.3, 0.8, 0.6), 0.8, 256, 512)
    sky = os.path.join(d, "sky.exr")
    if not os.path.exists(sky):
        h, w = 128, 256
        elev = np.pi / 2 - np.pi * (np.arange(h) + 0.5) / h
        img = np.broadcast_to(sky_radiance(elev)[:, None, :], (h, w, 3)).astype(np.float32)
        mi.Bitmap(np.ascontiguousarray(img)).write(sky)
    for k, (verts, _) in enumerate(heavy_lights()):
        tri_soup_obj(os.path.join(d, f"light{k}.obj"), [(verts[0], verts[1], verts[2]), (verts[0], verts[2], verts[3])])
    for name, verts, _ in HEAVY_QUADS:
        tri_soup_obj(os.path.join(d, f"{name}.obj"), [(verts[0], verts[1], verts[2]), (verts[0], verts[2], verts[3])])
    toml = os.path.join(d, "scene.toml")
    lines = [
        "# Generated by scripts/bench_peers.py: the heavy benchmark scene (also built for Mitsuba).",
        "[camera]",
        f"from = {list(HEAVY_CAMERA['from'])}",
        f"to = {list(HEAVY_CAMERA['to'])}",
        f"fov = {HEAVY_CAMERA['fov']}",
        "[film]",
        f"resolution = {list(HEAVY_RES)}",
        'filter = { type = "box" }',
        "[render]",
        f"max_depth = {HEAVY_DEPTH}",
        "[materials.gold]",
        'type = "conductor"',
        f"eta = {list(HEAVY_GOLD['eta'])}",
        f"k = {list(HEAVY_GOLD['k'])}",
        "roughness = 0.3",
        "[materials.glass]",
        'type = "dielectric"',
        "ior = 1.5",
        "roughness = 0.3",
    ]
    for name, _, albedo in HEAVY_QUADS:
        lines += [f"[materials.{name}]", f"albedo = {list(albedo)}"]
    for k, (_, radiance) in enumerate(heavy_lights()):
        lines += [f"[materials.light{k}]", "albedo = 0", f"emission = {[round(c, 6) for c in radiance]}"]
    lines += ["[[lights]]", 'type = "environment"', 'file = "sky.exr"']
    lines += ["[[shapes]]", 'type = "obj"', 'file = "gold.obj"', 'material = "gold"']
    lines += ["[[shapes]]", 'type = "obj"', 'file = "glass.obj"', 'material = "glass"']
    for name, verts, _ in HEAVY_QUADS:
        lines += ["[[shapes]]", 'type = "quad"', f'name = "{name}"', f'material = "{name}"', f"vertices = {[list(v) for v in verts]}"]
    for k, (verts, _) in enumerate(heavy_lights()):
        lines += ["[[shapes]]", 'type = "quad"', f'name = "light{k}"', f'material = "light{k}"', f"vertices = {[list(v) for v in verts]}"]
    with open(toml, "w") as f:
        f.write("\n".join(lines) + "\n")
    return toml, tris


# ---------------------------------------------------------------------------------------------
# Mitsuba (run in a child process: `bench_peers.py mitsuba-worker ...`)
# ---------------------------------------------------------------------------------------------

def rgb(mi, c):
    return {"type": "rgb", "value": list(c)}


def mitsuba_scene(mi, scene, d, sampler):
    T = mi.ScalarTransform4f
    if scene == "cornell":
        res, fov, eye, target, depth = (256, 256), 39.3077, (0, 0, 3.9), (0, 0, 0), 8
    else:
        res, fov, eye, target, depth = HEAVY_RES, HEAVY_CAMERA["fov"], HEAVY_CAMERA["from"], HEAVY_CAMERA["to"], HEAVY_DEPTH
    s = {
        "type": "scene",
        "integrator": {"type": "path", "max_depth": depth},
        "sensor": {
            "type": "perspective",
            "fov": fov,
            "fov_axis": "y",
            "to_world": T().look_at(origin=list(eye), target=list(target), up=[0, 1, 0]),
            "film": {"type": "hdrfilm", "width": res[0], "height": res[1], "rfilter": {"type": "box"},
                     "pixel_format": "rgb"},
            "sampler": {"type": sampler, "sample_count": 1},
        },
    }
    black = {"type": "diffuse", "reflectance": rgb(mi, (0, 0, 0))}
    if scene == "cornell":
        os.makedirs(d, exist_ok=True)
        for name, verts, mat in CORNELL_QUADS:
            path = os.path.join(d, f"{name}.obj")
            tri_soup_obj(path, [(verts[0], verts[1], verts[2]), (verts[0], verts[2], verts[3])])
            shape = {"type": "obj", "filename": path, "face_normals": True}
            if mat == "light":
                shape["bsdf"] = black
                shape["emitter"] = {"type": "area", "radiance": rgb(mi, (17, 12, 4))}
            else:
                shape["bsdf"] = {"type": "diffuse", "reflectance": rgb(mi, CORNELL_ALBEDO[mat])}
            s[name] = shape
        for k, (t, deg, sc) in enumerate(CORNELL_BOXES):
            path = os.path.join(d, f"box{k}.obj")
            tri_soup_obj(path, box_triangles(t, deg, sc))
            s[f"box{k}"] = {"type": "obj", "filename": path, "face_normals": True,
                            "bsdf": {"type": "diffuse", "reflectance": rgb(mi, CORNELL_ALBEDO["white"])}}
    else:
        s["sky"] = {"type": "envmap", "filename": os.path.join(d, "sky.exr")}
        s["gold"] = {"type": "obj", "filename": os.path.join(d, "gold.obj"),
                     "bsdf": {"type": "roughconductor", "distribution": "ggx", "alpha": 0.09,
                              "eta": rgb(mi, HEAVY_GOLD["eta"]), "k": rgb(mi, HEAVY_GOLD["k"])}}
        s["glass"] = {"type": "obj", "filename": os.path.join(d, "glass.obj"),
                      "bsdf": {"type": "roughdielectric", "distribution": "ggx", "alpha": 0.09,
                               "int_ior": 1.5, "ext_ior": 1.0}}
        for name, _, albedo in HEAVY_QUADS:
            s[name] = {"type": "obj", "filename": os.path.join(d, f"{name}.obj"), "face_normals": True,
                       "bsdf": {"type": "diffuse", "reflectance": rgb(mi, albedo)}}
        for k, (_, radiance) in enumerate(heavy_lights()):
            s[f"light{k}"] = {"type": "obj", "filename": os.path.join(d, f"light{k}.obj"), "face_normals": True,
                              "bsdf": black, "emitter": {"type": "area", "radiance": rgb(mi, radiance)}}
    return s


def mitsuba_worker(args):
    import drjit as dr
    import mitsuba as mi
    mi.set_variant(args.variant)
    scene = mi.load_dict(mitsuba_scene(mi, args.scene, args.scene_dir, args.sampler), optimize=False)
    out = []
    for spp, seed, path in zip(args.spp, args.seeds, args.out):
        for attempt in range(2 if args.warm else 1):
            t0 = time.perf_counter()
            img = mi.render(scene, spp=spp, seed=seed)
            dr.eval(img)
            arr = np.array(img)[..., :3]
            seconds = time.perf_counter() - t0
        np.save(path, arr.astype(np.float64))
        out.append(seconds)
    print("__seconds " + json.dumps(out), flush=True)


# ---------------------------------------------------------------------------------------------
# Running and measuring
# ---------------------------------------------------------------------------------------------

def run(cmd):
    """Runs cmd; returns (stdout, stderr); a failure stops the benchmark with its stderr."""
    p = subprocess.run(cmd, capture_output=True, text=True)
    if p.returncode != 0:
        sys.exit(f"bench-peers: {' '.join(cmd)} failed:\n{p.stderr[-2000:]}")
    return p.stdout, p.stderr


def run_rss(cmd):
    """Runs cmd under /usr/bin/time -f %M; returns (stdout, stderr, peak RSS MB)."""
    out, err = run(["/usr/bin/time", "-f", "__maxrss %M"] + cmd)
    m = re.search(r"__maxrss (\d+)", err)
    return out, err, int(m.group(1)) / 1024.0 if m else float("nan")


def strata_render(strata, scene_file, spp, seed, sampler, out_exr, mi):
    cmd = [strata, "render", scene_file, "--spp", str(spp), "--seed", str(seed), "-o", out_exr]
    if sampler:
        cmd += ["--sampler", sampler]
    out, err, rss = run_rss(cmd)
    m = re.search(r"in ([0-9.]+) s \(\+([0-9.]+) s build\)", out + err)
    if not m:
        sys.exit(f"bench-peers: no timing in Strata's output:\n{out}{err}")
    img = np.array(mi.Bitmap(out_exr)).astype(np.float64)[..., :3]
    return img, float(m.group(1)), float(m.group(2)), rss


def mitsuba_renders(args, scene, variant, sampler, spps, seeds, tag, warm=True):
    d = os.path.join(args.dir, scene)
    outs = [os.path.join(args.dir, f"{scene}-{tag}-{spp}-{seed}.npy") for spp, seed in zip(spps, seeds)]
    cmd = [sys.executable, os.path.abspath(__file__), "mitsuba-worker", "--scene", scene, "--scene-dir", d,
           "--variant", variant, "--sampler", sampler, "--spp", *map(str, spps), "--seeds", *map(str, seeds),
           "--out", *outs] + (["--warm"] if warm else [])
    out, _, rss = run_rss(cmd)
    seconds = json.loads(re.search(r"__seconds (.*)", out).group(1))
    return [np.load(o) for o in outs], seconds, rss


def fit_time_to(points, target):
    """Least-squares fit of log RMSE = a + b log t; the t where it reaches target, and b."""
    t = np.log([p["seconds"] for p in points])
    r = np.log([p["rmse"] for p in points])
    b, a = np.polyfit(t, r, 1)
    return float(math.exp((math.log(target) - a) / b)), float(b)


def reference(args, scene, mi, strata_scene=None):
    """(image, per-pixel variance of the image) of a converged reference, cached in BENCH_DIR."""
    spp = args.ref_spp if scene == "cornell" else args.heavy_ref_spp
    path = os.path.join(args.dir, f"{scene}-reference{'-strata' if strata_scene else ''}-{spp}.npz")
    if os.path.exists(path):
        z = np.load(path)
        return z["image"], z["var"]
    half = spp // 2
    t0 = time.perf_counter()
    if strata_scene:
        a = strata_render(args.strata, strata_scene, half, 1001, None, os.path.join(args.dir, "ref-a.exr"), mi)[0]
        b = strata_render(args.strata, strata_scene, half, 1002, None, os.path.join(args.dir, "ref-b.exr"), mi)[0]
    else:
        (a, b), _, _ = mitsuba_renders(args, scene, "llvm_ad_rgb", "independent", [half, half], [1001, 1002], "ref",
                                       warm=False)
    image, var = (a + b) / 2, (a - b) ** 2 / 4
    np.savez(path, image=image, var=var)
    print(f"bench-peers: {scene} reference ({'Strata' if strata_scene else 'Mitsuba independent'}, "
          f"{spp} spp) in {time.perf_counter() - t0:.0f} s, mean {image.mean():.5f}", flush=True)
    return image, var


def rmse(img, ref, ref_var):
    """RMSE against the true image: the reference's own noise variance is subtracted."""
    mse = float(np.mean((img - ref) ** 2) - np.mean(ref_var))
    return math.sqrt(max(mse, 1e-30))


def bench_scene(args, scene, mi):
    d = os.path.join(args.dir, scene)
    if scene == "cornell":
        strata_scene, tris = os.path.join(REPO, "scenes/cornell-box/scene.toml"), 36
        mitsuba_renders(args, scene, "scalar_rgb", "independent", [1], [0], "probe", warm=False)  # writes the OBJs
        ref_m = ref_s = reference(args, scene, mi)
    else:
        strata_scene, tris = build_heavy(mi, d)
        ref_m = reference(args, scene, mi)
        ref_s = reference(args, scene, mi, strata_scene)
    rows = []
    ladder = args.ladder if scene == "cornell" else args.heavy_ladder
    for sampler in ("sobol", "independent"):
        pts, rss = [], 0.0
        for k, spp in enumerate(ladder):
            img, secs, build, r = strata_render(args.strata, strata_scene, spp, 7 + k, sampler,
                                                os.path.join(args.dir, f"{scene}-strata.exr"), mi)
            pts.append({"spp": spp, "seconds": secs, "build": build, "rmse": rmse(img, *ref_s),
                        "mean_rel": float(img.mean() / ref_s[0].mean() - 1)})
            rss = max(rss, r)
        rows.append({"renderer": "strata", "sampler": sampler, "points": pts, "peak_rss_mb": rss})
    for sampler in ("ldsampler", "independent"):
        imgs, secs, rss = mitsuba_renders(args, scene, "llvm_ad_rgb", sampler, ladder,
                                          [7 + k for k in range(len(ladder))], sampler)
        pts = [{"spp": spp, "seconds": s, "rmse": rmse(img, *ref_m), "mean_rel": float(img.mean() / ref_m[0].mean() - 1)}
               for spp, s, img in zip(ladder, secs, imgs)]
        rows.append({"renderer": "mitsuba", "sampler": sampler, "points": pts, "peak_rss_mb": rss})
    for row in rows:
        row["seconds_to_target"], row["slope"] = fit_time_to(row["points"], args.target)
        # The same from the largest spp alone, assuming RMSE falls as 1/sqrt(t) from there on.
        last = row["points"][-1]
        row["seconds_to_target_sqrt"] = last["seconds"] * (last["rmse"] / args.target) ** 2
    best = {r: min(x["seconds_to_target"] for x in rows if x["renderer"] == r) for r in ("strata", "mitsuba")}
    result = {"scene": scene, "triangles": tris, "rows": rows, "best_ratio": best["strata"] / best["mitsuba"],
              "independent_ratio": rows[1]["seconds_to_target"] / rows[3]["seconds_to_target"]}
    if scene == "heavy":
        result["reference_mean_diff"] = float(ref_s[0].mean() / ref_m[0].mean() - 1)
    return result


def print_table(results, target):
    print(f"\nseconds to RMSE {target} (fit of log RMSE vs log t over the ladder; render time only)")
    print(f"{'scene':8} {'renderer':8} {'sampler':11} {'spp ladder':>18} {'s @ max spp':>11} {'RMSE @ max':>10} "
          f"{'mean vs ref':>11} {'slope':>6} {'s to target':>11} {'(1/sqrt t)':>10} {'peak RSS':>9}")
    for res in results:
        for row in res["rows"]:
            last = row["points"][-1]
            ladder = ",".join(str(p["spp"]) for p in row["points"])
            print(f"{res['scene']:8} {row['renderer']:8} {row['sampler']:11} {ladder:>18} {last['seconds']:11.2f} "
                  f"{last['rmse']:10.5f} {100 * last['mean_rel']:+10.2f}% {row['slope']:6.2f} "
                  f"{row['seconds_to_target']:11.2f} {row['seconds_to_target_sqrt']:10.2f} {row['peak_rss_mb']:7.0f}MB")
        print(f"{res['scene']:8} Strata/Mitsuba, best sampler each: {res['best_ratio']:.2f}; "
              f"independent vs independent: {res['independent_ratio']:.2f}")
        if "reference_mean_diff" in res:
            print(f"{res['scene']:8} the two converged references' means differ by {100 * res['reference_mean_diff']:+.2f}%")


def main():
    if len(sys.argv) > 1 and sys.argv[1] == "mitsuba-worker":
        p = argparse.ArgumentParser()
        p.add_argument("mode")
        p.add_argument("--scene")
        p.add_argument("--scene-dir")
        p.add_argument("--variant")
        p.add_argument("--sampler")
        p.add_argument("--spp", type=int, nargs="+")
        p.add_argument("--seeds", type=int, nargs="+")
        p.add_argument("--out", nargs="+")
        p.add_argument("--warm", action="store_true")
        return mitsuba_worker(p.parse_args())
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--strata", required=True)
    p.add_argument("--dir", required=True)
    p.add_argument("--scenes", nargs="+", default=["cornell", "heavy"])
    p.add_argument("--target", type=float, default=TARGET_RMSE)
    smoke = os.environ.get("BENCH_SMOKE") == "1"
    p.add_argument("--ladder", type=int, nargs="+", default=[4, 16] if smoke else [16, 64, 256])
    p.add_argument("--heavy-ladder", type=int, nargs="+", default=[4, 16] if smoke else [16, 64, 256])
    p.add_argument("--ref-spp", type=int, default=32 if smoke else 8192)
    p.add_argument("--heavy-ref-spp", type=int, default=8 if smoke else 1024)
    args = p.parse_args()
    args.dir = os.path.abspath(args.dir)
    args.strata = os.path.abspath(args.strata)
    import mitsuba as mi
    mi.set_variant("scalar_rgb")  # for mi.Bitmap only
    cpu = next((l.split(":", 1)[1].strip() for l in open("/proc/cpuinfo") if l.startswith("model name")), "?")
    print(f"bench-peers: {cpu}, {os.cpu_count()} cores, load {os.getloadavg()[0]:.2f}; "
          f"{subprocess.run([args.strata, '--version'], capture_output=True, text=True).stdout.strip()}, "
          f"mitsuba {mi.__version__}{' (SMOKE: tiny ladder, numbers meaningless)' if smoke else ''}", flush=True)
    results = [bench_scene(args, s, mi) for s in args.scenes]
    print_table(results, args.target)
    with open(os.path.join(args.dir, "bench-peers.json"), "w") as f:
        json.dump({"cpu": cpu, "cores": os.cpu_count(), "target_rmse": args.target, "smoke": smoke,
                   "results": results}, f, indent=1)
    print(f"\nbench-peers: JSON in {os.path.join(args.dir, 'bench-peers.json')}")


if __name__ == "__main__":
    main()
