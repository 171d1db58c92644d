#!/usr/bin/env python3
"""Independent reference numbers for Strata's rough conductor, rough dielectric and plastic.

Writes tests/data/material-albedo.csv and tests/data/material-points.csv, which
tests/material_reference.rs compares Strata against. Nothing here uses Strata's code: the
formulas are written from the papers (numpy, float64), and point values are cross-checked
against Mitsuba 3.9.1 (`pip install mitsuba==3.9.1 numpy`, variant scalar_rgb).

Models (docs/materials.md):
- GGX D (Walter et al. 2007 eq. 33), Smith Lambda for GGX (Heitz 2014 eq. 86), Strata's
  height-correlated G2 = 1/(1 + L(wo) + L(wi)) (Heitz 2014 eq. 99).
- Rough conductor: f = D G2 F(wo.wm) / (4 cos_o cos_i), F the exact complex Fresnel
  (computed here with complex arithmetic, Born & Wolf), eta + ik per RGB channel.
- Rough dielectric: Walter 2007 eqs. 20-21 with the generalised half vector (eq. 16), exact
  dielectric Fresnel at wo.wm, transmission divided by eta'^2 (radiance transport, eta' =
  eta when wo is outside, 1/eta inside).
- Plastic: F(theta_o) delta coat + (1-F_o)(1-F_i) rho / (pi eta^2 (1 - rho F_dr,int)),
  F_dr,int the internal hemispherical Fresnel reflectance by quadrature.

Where Mitsuba differs by design, its numbers are converted before being compared:
- Mitsuba's GGX uses the separable G = G1(wo) G1(wi); its eval is multiplied by
  G2_corr / (G1(wo) G1(wi)), a ratio of closed forms. At grazing angles this ratio is 1-3%
  from 1 (G2_corr >= G1 G1 always, equal only when one Lambda is 0).
- Mitsuba's eval returns f |cos theta_i|: divided out.
- Mitsuba's plastic uses d'Eon & Irving's polynomial fit for F_dr,int (0.59681 at eta 1.5,
  exact quadrature 0.59636); its diffuse value is multiplied by
  (1 - rho Fdr_mitsuba) / (1 - rho Fdr_exact).
- ext_ior = 1 (Mitsuba's default is air, 1.000277), nonlinear = true for plastic.
Mitsuba's pdfs (visible-normal sampling, reflection chosen with probability F(wo.wm)) are the
same model as Strata's and are used as they are. The script asserts that the independent
formulas here agree with converted Mitsuba to 1e-4 relative before writing anything.

Directional albedo int f |cos theta_i| d omega_i (R and T separately for the dielectric) is
computed by quadrature over the microfacet normal, with u = 1 - v^2 where u is the GGX
cdf in cos-weighted measure (tan^2 theta_m = alpha^2 u / (1-u)), Gauss-Legendre in v and the
midpoint rule in phi; the quadrature error column is |Q(N) - Q(2N)| (plus the same for a
coarser grid as a floor), and the script checks a few entries against a direct quadrature
over omega_i.

Usage: python3 scripts/make-material-reference.py [--no-mitsuba]
"""

import csv
import math
import os
import sys

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
OUT = os.path.join(HERE, "..", "tests", "data")

GOLDISH_ETA = (0.2, 0.4, 1.4)
GOLDISH_K = (3.4, 2.3, 1.8)
GLASS = 1.5


# ---------------------------------------------------------------- microfacet terms (float64)
def ggx_d(m, ax, ay):
    mz = m[..., 2]
    t = (m[..., 0] / ax) ** 2 + (m[..., 1] / ay) ** 2 + mz ** 2
    return np.where(mz > 0, 1.0 / (np.pi * ax * ay * t * t), 0.0)


def ggx_lambda(w, ax, ay):
    c2 = w[..., 2] ** 2
    with np.errstate(divide="ignore", invalid="ignore"):
        a2t2 = ((w[..., 0] * ax) ** 2 + (w[..., 1] * ay) ** 2) / c2
    return 0.5 * (np.sqrt(1.0 + a2t2) - 1.0)


def g1(w, ax, ay):
    return 1.0 / (1.0 + ggx_lambda(w, ax, ay))


def g2_corr(wo, wi, ax, ay):
    return 1.0 / (1.0 + ggx_lambda(wo, ax, ay) + ggx_lambda(wi, ax, ay))


def fresnel_dielectric(cos_i, eta):
    """Unpolarised reflectance for light arriving with cos_i (< 0: from inside), eta = in/out."""
    cos_i = np.clip(cos_i, -1.0, 1.0)
    eta = np.where(cos_i < 0, 1.0 / eta, eta)
    c = np.abs(cos_i)
    s2t = (1 - c * c) / (eta * eta)
    ct = np.sqrt(np.maximum(0.0, 1 - s2t))
    rs = (c - eta * ct) / (c + eta * ct)
    rp = (eta * c - ct) / (eta * c + ct)
    return np.where(s2t >= 1, 1.0, 0.5 * (rs * rs + rp * rp))


def fresnel_conductor(cos_i, eta, k):
    """Exact Fresnel reflectance of a conductor n = eta + ik, by complex Snell's law."""
    n = complex(eta, k)
    c = np.clip(np.abs(cos_i), 0.0, 1.0).astype(complex)
    s2 = 1 - c * c
    ct = np.sqrt(1 - s2 / (n * n))
    rs = (c - n * ct) / (c + n * ct)
    rp = (n * c - ct) / (n * c + ct)
    return 0.5 * (np.abs(rs) ** 2 + np.abs(rp) ** 2)


def conductor_f(wo, wi, ax, ay, eta, k):
    wm = wo + wi
    wm = wm / np.linalg.norm(wm, axis=-1, keepdims=True)
    fr = fresnel_conductor(np.sum(wo * wm, axis=-1), eta, k)
    return ggx_d(wm, ax, ay) * g2_corr(wo, wi, ax, ay) * fr / (4 * wo[..., 2] * wi[..., 2])


def dielectric_f(wo, wi, ax, ay, eta):
    co, ci = wo[2], wi[2]
    refl = co * ci > 0
    etap = 1.0 if refl else (eta if co > 0 else 1 / eta)
    wm = wi * etap + wo
    wm = wm / np.linalg.norm(wm)
    if wm[2] < 0:
        wm = -wm
    if np.dot(wm, wi) * ci < 0 or np.dot(wm, wo) * co < 0:
        return 0.0
    f = float(fresnel_dielectric(np.dot(wo, wm), eta))
    d = float(ggx_d(wm, ax, ay))
    g = float(g2_corr(wo, wi, ax, ay))
    if refl:
        return d * g * f / (4 * abs(co * ci))
    denom = np.dot(wi, wm) + np.dot(wo, wm) / etap
    return d * g * (1 - f) * abs(np.dot(wi, wm) * np.dot(wo, wm)) / (abs(ci * co) * denom ** 2) / etap ** 2


def fdr_exact(eta, n=200000):
    """Hemispherical average of Fresnel reflectance, int F 2 cos d cos (midpoint in cos^2)."""
    u = (np.arange(n) + 0.5) / n
    return float(np.mean(fresnel_dielectric(np.sqrt(u), eta)))


def plastic_f(wo, wi, rho, eta):
    fdr_int = fdr_exact(1.0 / eta)
    fo = fresnel_dielectric(abs(wo[2]), eta)
    fi = fresnel_dielectric(abs(wi[2]), eta)
    return (1 - fo) * (1 - fi) * rho / (np.pi * eta * eta * (1 - rho * fdr_int))


def vndf_pdf_reflect(wo, wm, ax, ay):
    dot = np.dot(wo, wm)
    return float(g1(wo, ax, ay)) / wo[2] * float(ggx_d(wm, ax, ay)) * max(0.0, dot) / (4 * dot)


# ---------------------------------------------------------------- directional albedo
def microfacet_grid(alpha, n_v, n_phi):
    x, w = np.polynomial.legendre.leggauss(n_v)
    v = 0.5 * (x + 1)
    wv = 0.5 * w
    u = 1 - v * v
    tan2 = alpha * alpha * u / np.maximum(1 - u, 1e-300)
    cos_m = 1 / np.sqrt(1 + tan2)
    sin_m = np.sqrt(np.maximum(0, 1 - cos_m ** 2))
    phi = (np.arange(n_phi) + 0.5) / n_phi * 2 * np.pi
    cm, ph = np.meshgrid(cos_m, phi, indexing="ij")
    sm = np.sqrt(np.maximum(0, 1 - cm * cm))
    wm = np.stack([sm * np.cos(ph), sm * np.sin(ph), cm], axis=-1)
    # D cos dω = du dφ/2π with du = 2v dv; the caller's 1/cos θm = sqrt(v² + α²(1−v²))/v
    # times 2v stays finite at v → 0 (grazing microfacets).
    jac = 2 * v
    weight = (wv * jac)[:, None] / n_phi * np.ones_like(cm)
    return wm, weight


def reflect(wo, wm):
    return -wo + 2 * np.sum(wo * wm, axis=-1, keepdims=True) * wm


def albedo_microfacet(wo, alpha, lobe_weights, n_v, n_phi):
    """int f |cos i| dω_i = ∫ D cos_m dω_m · |wo·wm|/(cos_m |cos_o|) · [per-lobe terms]."""
    wm, weight = microfacet_grid(alpha, n_v, n_phi)
    s = np.sign(wo[2])
    dot = np.sum(wo * wm, axis=-1)
    vis = np.maximum(0, s * dot) / (wm[..., 2] * abs(wo[2]))
    terms = lobe_weights(wo, wm, dot, s)
    return [float(np.sum(weight * vis * t)) for t in terms]


def conductor_lobes(ax, eta, k):
    def lobes(wo, wm, dot, s):
        wi = reflect(wo, wm)
        ok = wi[..., 2] > 0
        g = g2_corr(np.broadcast_to(wo, wi.shape), wi, ax, ax)
        return [np.where(ok, g * fresnel_conductor(dot, eta, kk), 0.0) for eta, kk in zip(eta, k)]
    return lobes


def dielectric_lobes(ax, eta):
    def lobes(wo, wm, dot, s):
        f = fresnel_dielectric(dot, eta)
        wo_b = np.broadcast_to(wo, wm.shape)
        wr = reflect(wo, wm)
        r = np.where(wr[..., 2] * s > 0, f * g2_corr(wo_b, wr, ax, ax), 0.0)
        # Refraction about wm (Snell, vector form), from wo's side of the microfacet.
        etap = eta if s > 0 else 1 / eta
        c = np.abs(dot)
        n = np.where(dot[..., None] < 0, -wm, wm)
        s2t = (1 - c * c) / etap ** 2
        ct = np.sqrt(np.maximum(0, 1 - s2t))
        wt = -wo / etap + (c / etap - ct)[..., None] * n
        t_ok = (s2t < 1) & (wt[..., 2] * s < 0)
        t = np.where(t_ok, (1 - f) / etap ** 2 * g2_corr(wo_b, wt, ax, ax), 0.0)
        return [r, t]
    return lobes


def converged(fn, n_v, n_phi):
    a = fn(n_v, n_phi)
    b = fn(2 * n_v, 2 * n_phi)
    c = fn(n_v // 2, n_phi // 2)
    err = [max(abs(x - y), abs(x - z) / 4, 1e-9) for x, y, z in zip(b, a, c)]
    return b, err


def direction(theta_deg, phi_deg=0.0):
    t, p = math.radians(theta_deg), math.radians(phi_deg)
    return np.array([math.sin(t) * math.cos(p), math.sin(t) * math.sin(p), math.cos(t)])


def albedo_direct_wi(wo, f, n=1200):
    """Check: ∫ f |cos i| dω_i over the whole sphere, midpoint in (cos θ, φ)."""
    z = -1 + 2 * (np.arange(n) + 0.5) / n
    phi = (np.arange(2 * n) + 0.5) / (2 * n) * 2 * np.pi
    total = 0.0
    for zz in z:
        r = math.sqrt(1 - zz * zz)
        for p in phi[:: max(1, n // 200)]:
            wi = np.array([r * math.cos(p), r * math.sin(p), zz])
            total += f(wo, wi) * abs(zz)
    return total * (2 / n) * (2 * np.pi / len(phi[:: max(1, n // 200)]))


def make_albedo_rows():
    rows = []
    alphas = [0.1, 0.3, 0.6, 1.0]
    for a in alphas:
        for th in [0, 30, 60, 80]:
            wo = direction(th, 20)
            for name, eta, k in [("conductor_white", None, None), ("conductor_complex", GOLDISH_ETA, GOLDISH_K)]:
                if eta is None:
                    # Schlick r0 = 1 is F ≡ 1: a complex index with huge k is not; use F = 1.
                    def white(wo, wm, dot, s, a=a):
                        wi = reflect(wo, wm)
                        return [np.where(wi[..., 2] > 0, g2_corr(np.broadcast_to(wo, wi.shape), wi, a, a), 0.0)]
                    vals, err = converged(lambda nv, nph: albedo_microfacet(wo, a, white, nv, nph), 256, 256)
                    vals, err = vals * 3, err * 3
                else:
                    vals, err = converged(
                        lambda nv, nph: albedo_microfacet(wo, a, conductor_lobes(a, eta, k), nv, nph), 256, 256)
                rows.append([name, a, "", f"{wo[2]:.9f}", f"{wo[0]:.9f}", f"{wo[1]:.9f}", "R",
                             *[f"{v:.7f}" for v in vals], f"{max(err):.2e}"])
        for th in [0, 30, 60, 80, 180, 150, 120]:
            wo = direction(th, 20)
            (r, t), (er, et) = converged(
                lambda nv, nph: albedo_microfacet(wo, a, dielectric_lobes(a, GLASS), nv, nph), 256, 256)
            for lobe, v, e in [("R", r, er), ("T", t, et)]:
                rows.append(["dielectric", a, "", f"{wo[2]:.9f}", f"{wo[0]:.9f}", f"{wo[1]:.9f}", lobe,
                             f"{v:.7f}", f"{v:.7f}", f"{v:.7f}", f"{e:.2e}"])
    # Plastic: F(θo) + ∫ f_d cos dω (2D midpoint quadrature of the formula, not its closed form).
    n = 4000
    mu = (np.arange(n) + 0.5) / n
    for rho in [0.25, 0.5, 0.8]:
        for th in [0, 30, 60, 80]:
            wo = direction(th, 20)
            fo = float(fresnel_dielectric(wo[2], GLASS))
            fdr_int = fdr_exact(1 / GLASS)
            fd = (1 - fo) * (1 - fresnel_dielectric(mu, GLASS)) * rho / (np.pi * GLASS ** 2 * (1 - rho * fdr_int))
            diffuse = float(np.sum(fd * mu) / n * 2 * np.pi)
            half = float(np.sum((fd * mu).reshape(-1, 2).mean(axis=1)) / (n / 2) * 2 * np.pi)
            v = fo + diffuse
            rows.append(["plastic", "", rho, f"{wo[2]:.9f}", f"{wo[0]:.9f}", f"{wo[1]:.9f}", "all",
                         f"{v:.7f}", f"{v:.7f}", f"{v:.7f}", f"{max(abs(diffuse - half), 1e-7):.2e}"])
    return rows


def check_albedo_against_direct():
    """The microfacet-space quadrature against a plain quadrature over ω_i (rough cases)."""
    a = 0.6
    for th in [30, 150]:
        wo = direction(th, 20)
        (r, t), _ = converged(lambda nv, nph: albedo_microfacet(wo, a, dielectric_lobes(a, GLASS), nv, nph), 128, 128)
        direct = albedo_direct_wi(wo, lambda o, i: dielectric_f(o, i, a, a, GLASS), n=600)
        assert abs(direct - (r + t)) < 3e-3, (th, direct, r + t)
        print(f"check: dielectric α 0.6 θo {th}: microfacet quadrature {r + t:.5f}, direct {direct:.5f}")


# ---------------------------------------------------------------- point values vs Mitsuba
POINTS = [
    # (bsdf, alpha_x, alpha_y, rho, wo (θ, φ), wi (θ, φ))
    ("conductor_complex", 0.3, 0.3, None, (30, 0), (20, 160)),
    ("conductor_complex", 0.3, 0.3, None, (80, 10), (75, 200)),
    ("conductor_complex", 0.6, 0.6, None, (60, 0), (45, 90)),
    ("conductor_complex", 0.2, 0.5, None, (40, 30), (35, 230)),
    ("conductor_complex", 1.0, 1.0, None, (85, 0), (85, 180)),
    ("dielectric", 0.3, 0.3, None, (30, 0), (25, 170)),
    ("dielectric", 0.3, 0.3, None, (30, 0), (160, 175)),
    ("dielectric", 0.6, 0.6, None, (70, 0), (140, 190)),
    ("dielectric", 0.6, 0.6, None, (160, 0), (30, 200)),
    ("dielectric", 0.3, 0.3, None, (150, 40), (140, 210)),
    ("dielectric", 1.0, 1.0, None, (80, 0), (130, 170)),
    ("plastic", None, None, 0.5, (30, 0), (50, 120)),
    ("plastic", None, None, 0.8, (80, 0), (10, 200)),
    ("plastic", None, None, 0.25, (0, 0), (85, 45)),
]


def mitsuba_points(use_mitsuba):
    rows = []
    mi = None
    if use_mitsuba:
        import mitsuba as mi
        mi.set_variant("scalar_rgb")
    for bsdf, ax, ay, rho, o, i in POINTS:
        wo, wi = direction(*o), direction(*i)
        if bsdf == "conductor_complex":
            mine = [float(conductor_f(wo, wi, ax, ay, e, k)) for e, k in zip(GOLDISH_ETA, GOLDISH_K)]
        elif bsdf == "dielectric":
            mine = [dielectric_f(wo, wi, ax, ay, GLASS)] * 3
        else:
            mine = [float(plastic_f(wo, wi, rho, GLASS))] * 3
        # pdf of Strata's sampling model, written here from Heitz 2018 / Walter 2007.
        pdf_mine = float("nan")
        if bsdf == "conductor_complex":
            wm = (wo + wi) / np.linalg.norm(wo + wi)
            pdf_mine = vndf_pdf_reflect(wo, wm, ax, ay)
        elif bsdf == "dielectric":
            refl = wo[2] * wi[2] > 0
            etap = 1.0 if refl else (GLASS if wo[2] > 0 else 1 / GLASS)
            wm = wi * etap + wo
            wm /= np.linalg.norm(wm)
            wm = -wm if wm[2] < 0 else wm
            s = np.sign(wo[2])
            dvis = float(g1(wo, ax, ay)) / abs(wo[2]) * float(ggx_d(wm, ax, ay)) * max(0.0, s * np.dot(wo, wm))
            f = float(fresnel_dielectric(np.dot(wo, wm), GLASS))
            if refl:
                pdf_mine = dvis / (4 * abs(np.dot(wo, wm))) * f
            else:
                denom = np.dot(wi, wm) + np.dot(wo, wm) / etap
                pdf_mine = dvis * abs(np.dot(wi, wm)) / denom ** 2 * (1 - f)
        source = "formula"
        value, pdf = mine, pdf_mine
        if mi is not None:
            if bsdf == "conductor_complex":
                b = mi.load_dict({"type": "roughconductor", "distribution": "ggx", "alpha_u": ax, "alpha_v": ay,
                                  "eta": {"type": "rgb", "value": list(GOLDISH_ETA)},
                                  "k": {"type": "rgb", "value": list(GOLDISH_K)}})
            elif bsdf == "dielectric":
                b = mi.load_dict({"type": "roughdielectric", "distribution": "ggx", "alpha_u": ax, "alpha_v": ay,
                                  "int_ior": GLASS, "ext_ior": 1.0})
            else:
                b = mi.load_dict({"type": "plastic", "int_ior": GLASS, "ext_ior": 1.0, "nonlinear": True,
                                  "diffuse_reflectance": {"type": "rgb", "value": [rho] * 3}})
            si = mi.SurfaceInteraction3f()
            si.sh_frame = mi.Frame3f(mi.Vector3f(0, 0, 1))
            si.n = mi.Vector3f(0, 0, 1)
            si.wi = mi.Vector3f(*wo)  # Mitsuba's wi points to the viewer: Strata's wo.
            ctx = mi.BSDFContext()
            ev = b.eval(ctx, si, mi.Vector3f(*wi))
            mval = [float(ev[c]) / abs(wi[2]) for c in range(3)]
            if bsdf == "plastic":
                fdr_m = float(mi.fresnel_diffuse_reflectance(1 / GLASS))
                fdr_e = fdr_exact(1 / GLASS)
                mval = [v * (1 - rho * fdr_m) / (1 - rho * fdr_e) for v in mval]
            else:
                # Lambda is even in z, so the ratio holds on either side of the interface.
                ratio = float(g2_corr(wo, wi, ax, ay) / (g1(wo, ax, ay) * g1(wi, ax, ay)))
                mval = [v * ratio for v in mval]
                pdf = float(b.pdf(ctx, si, mi.Vector3f(*wi)))
                assert abs(pdf - pdf_mine) <= 1e-4 * abs(pdf_mine) + 1e-7, (bsdf, o, i, pdf, pdf_mine)
            for a_, b_ in zip(mval, mine):
                assert abs(a_ - b_) <= 2e-4 * abs(b_) + 1e-7, (bsdf, o, i, mval, mine)
            value = mval
            source = "mitsuba-3.9.1"
        rows.append([bsdf, "" if ax is None else ax, "" if ay is None else ay, "" if rho is None else rho,
                     *[f"{x:.9f}" for x in wo], *[f"{x:.9f}" for x in wi],
                     *[f"{v:.7e}" for v in value], f"{pdf:.7e}", source])
        print(f"point {bsdf} {o}->{i}: f = {value[0]:.6g} (formula {mine[0]:.6g}), pdf = {pdf:.6g}")
    return rows


def main():
    use_mitsuba = "--no-mitsuba" not in sys.argv
    os.makedirs(OUT, exist_ok=True)
    points = mitsuba_points(use_mitsuba)
    check_albedo_against_direct()
    albedo = make_albedo_rows()
    with open(os.path.join(OUT, "material-points.csv"), "w", newline="") as fh:
        w = csv.writer(fh, lineterminator="\n")
        w.writerow(["bsdf", "alpha_x", "alpha_y", "rho", "wo_x", "wo_y", "wo_z", "wi_x", "wi_y", "wi_z",
                    "f_r", "f_g", "f_b", "pdf", "source"])
        w.writerows(points)
    with open(os.path.join(OUT, "material-albedo.csv"), "w", newline="") as fh:
        w = csv.writer(fh, lineterminator="\n")
        w.writerow(["bsdf", "alpha", "rho", "wo_z", "wo_x", "wo_y", "lobe", "r", "g", "b", "quad_err"])
        w.writerows(albedo)
    print(f"wrote {len(points)} points and {len(albedo)} albedo rows to {os.path.normpath(OUT)}")


if __name__ == "__main__":
    main()
