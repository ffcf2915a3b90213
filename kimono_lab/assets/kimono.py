"""Procedural kimono from the straight-cut pattern, fitted to the body in its T rest pose.

Layout (all lengths in metres, body faces -Y, wearer's left = +X):

The garment is laid out on a regular lattice in the frontal (X, Z) plane with spacing h.
Three layers live on that lattice:

* back   -- the two back mihogoro panels (sewn at centre back) plus the back halves of
            both sode (sleeves); its top edge is the shoulder fold / sleeve fold and the
            back neckline (where the eri sits);
* front-left  (outer, "uwamae") -- the wearer's left front mihogoro + okumi + the front
            half of the left sleeve; its front edge runs from the left side of the neck
            diagonally across the chest to the wearer's right hip (left over right);
* front-right (inner, "shitamae") -- mirror image, lying under the left one.

Seams where the pattern is sewn are *shared vertices* between the back layer and a front
layer: the shoulder/sleeve fold (sode-yama), the side seams below the armhole, the sleeve
bottom (sode-zoko) and the sleeve's outer edge below the cuff opening (sode-guchi).
Left open, as on a real kimono: the hem, the neckline/front edges (eri), the cuff opening,
the furi (the sleeve's inner edge below the 23 cm armhole, sode-tsuke), and the slit
between furi and body side.  The sleeve is attached to the body only along the armhole.

Each layer is pushed off the body along Y by ray casting (front/back surface + ease);
front and back meet with zero thickness at the shared seams.  The eri is a 5 cm band
along the neckline and the front edges down to the obi; the obi is a band around the
waist.  Both get their own material and form the pin group for the cloth simulation.
"""
import math

import numpy as np

# Pattern measurements (metres) -- typical women's komon, scaled to this 1.67 m body.
P = dict(
    h=0.0089,           # lattice spacing (sets the resolution: ~27k faces)
    neck_half=0.075,    # half width of the collar at the neck base (eri-kuri)
    side_ease=0.045,    # garment half width W = widest torso half width + this
    hem_z=0.10,         # hem height above the soles (near the ankles)
    sleeve_len=0.49,    # sode-take: fold to bottom of the tamoto
    armhole=0.23,       # sode-tsuke: sleeve sewn to the body over this length
    cuff=0.22,          # sode-guchi: cuff opening from the fold down
    overlap=0.12,       # the outer front edge reaches x = -overlap (wearer's right)
    ease=0.016,         # general ease off the body
    obi_ease=0.007,     # the obi is tight
    obi_below=0.11,     # obi band below / above the narrowest waist
    obi_above=0.14,
    eri_width=0.05,
    layer_gap=0.008,    # outer front panel lies this far over the inner one
)


def _smooth1d(a, n):
    if n <= 1:
        return a
    k = np.ones(n) / n
    pad = n // 2
    ap = np.pad(a, (pad, n - 1 - pad), mode="edge")
    return np.convolve(ap, k, mode="valid")


def _smoothstep(t):
    t = np.clip(t, 0.0, 1.0)
    return t * t * (3 - 2 * t)


class Kimono:
    """Mesh arrays + per-vertex metadata."""

    def __init__(self):
        self.verts = None   # (n,3)
        self.faces = None   # list of tuples
        self.face_mat = None  # 0 kimono, 1 obi, 2 eri
        self.pin = None     # (n,) in [0,1]
        self.eri_side = None  # (n,) metres inside the eri band's inner edge, negative outside
        self.layer = None   # (n,) 0 back, 1 front-left, 2 front-right (shared -> 0)
        self.lattice = None  # (n,2) int (i, j)
        self.region = None  # (n,) 0 torso, 1 left sleeve, -1 right sleeve
        self.info = {}


def build_kimono(body_obj, arm_obj, params=None):
    """Fit the kimono to the (T rest) body.  Returns a Kimono."""
    from mathutils import Vector
    from mathutils.bvhtree import BVHTree

    p = dict(P)
    if params:
        p.update(params)
    h = p["h"]
    me = body_obj.data
    bco = np.array([v.co[:] for v in me.vertices])
    polys = [tuple(pl.vertices) for pl in me.polygons]
    bvh = BVHTree.FromPolygons([tuple(c) for c in bco], polys, all_triangles=False)

    bones = arm_obj.data.bones
    sh = np.array(bones["LeftArm"].head_local)
    wrist = np.array(bones["LeftHand"].head_local)
    neck = np.array(bones["Neck"].head_local)
    arm_c_z = sh[2]

    # torso-only body points: exclude arms (weights of the arm chain) by x at shoulder
    torso_mask = np.abs(bco[:, 0]) < sh[0] - 0.01
    tz = bco[torso_mask]
    # garment half width from the widest torso below the armpits
    below = tz[(tz[:, 2] > 0.75) & (tz[:, 2] < arm_c_z - 0.1)]
    W_raw = np.abs(below[:, 0]).max() + p["side_ease"]
    iW = int(round(W_raw / h))
    W = iW * h
    cells_out = int(round((wrist[0] - 0.015) / h))
    X_out = cells_out * h

    # waist: narrowest torso half-depth*width between 0.95 and 1.2
    zs = np.arange(0.9, 1.25, 0.01)
    girth = []
    for z in zs:
        s = tz[np.abs(tz[:, 2] - z) < 0.01]
        girth.append(np.ptp(s[:, 0]) + np.ptp(s[:, 1]))
    z_waist = float(zs[int(np.argmin(girth))])
    obi_lo, obi_hi = z_waist - p["obi_below"], z_waist + p["obi_above"]

    # shoulder line: top surface by downward rays, made monotone outward along the arm
    xs = np.arange(-cells_out, cells_out + 1) * h
    z_from = neck[2] + 0.085  # below the chin: the neck base, not the head
    ztop_raw = np.full(len(xs), -1.0)
    for k, x in enumerate(xs):
        best = -1.0
        for y in np.linspace(-0.12, 0.10, 12):
            hit = bvh.ray_cast(Vector((x, y, z_from)), Vector((0, 0, -1)))
            if hit[0] is not None:
                best = max(best, hit[0][2])
        ztop_raw[k] = best
    xn = p["neck_half"]
    ax = np.abs(xs)
    # neck region: collar sits at the neck base (height of the body top at x = neck_half)
    z_neckbase = np.interp(xn, ax[xs >= 0], ztop_raw[xs >= 0])
    ztop = ztop_raw.copy()
    ztop[ax <= xn] = z_neckbase
    # outward of the neck: monotone non-increasing in |x| (straight sleeve fold)
    for sgn in (1, -1):
        idx = np.nonzero((sgn * xs) >= 0)[0]
        idx = idx[np.argsort(sgn * xs[idx])]
        run = -1e9
        for k in idx[::-1]:
            run = max(run, ztop[k])
            ztop[k] = run
    ztop = _smooth1d(ztop + p["ease"], 5)
    z_neckbase = float(ztop[np.argmin(np.abs(ax - xn))])
    ztop[ax <= xn] = z_neckbase
    z_ref = float(np.interp(W, xs, ztop))

    J_t = int(round((z_ref - p["hem_z"]) / h))
    J_s = int(round(p["sleeve_len"] / h))
    j_ah = int(round(p["armhole"] / h))
    j_cuff = int(round(p["cuff"] / h))
    blend = 0.25

    def zrow(i, j):
        x_off = ztop[i + cells_out] - z_ref
        return z_ref - j * h + x_off * max(0.0, 1.0 - j * h / blend)

    # ---- cells of the silhouette -------------------------------------------------
    def cell_in(i, j):
        xc = (i + 0.5) * h
        a = abs(xc)
        if a < W:
            return j < J_t
        if a < W + h:          # bridge between body and sleeve: only at the armhole
            return j < j_ah
        if a < X_out:
            return j < J_s
        return False

    # front edge of the outer (wearer's left) panel as a function of z
    z_vtop = z_neckbase
    z_vbot = obi_hi

    def edge_L(z):
        if z <= z_vbot:
            return -p["overlap"]
        t = (z - z_vbot) / (z_vtop - z_vbot)
        return -p["overlap"] + t * (xn + p["overlap"])

    # lattice vertex coordinates
    def vxz(i, j):
        return i * h, zrow(i, j)

    def joined(i, j):
        a = abs(i)
        if j == 0 and a * h >= xn - 1e-9:
            return True
        if a == iW and j >= j_ah:
            return True
        if j == J_s and a >= iW + 1:
            return True
        if a == cells_out and j >= j_cuff:
            return True
        return False

    cells = [(i, j) for j in range(J_t) for i in range(-cells_out, cells_out) if cell_in(i, j)]

    def front_in(layer, i, j):
        x, z = vxz(i, j)
        e = edge_L(z)
        if layer == 1:
            return x >= e - 0.5 * h
        return -x >= e - 0.5 * h

    # ---- vertex ids ----------------------------------------------------------------
    vid = {}
    meta = []  # (layer, i, j)

    def get(layer, i, j):
        key = (0, i, j) if (layer == 0 or joined(i, j)) else (layer, i, j)
        if key not in vid:
            vid[key] = len(meta)
            meta.append(key)
        return vid[key]

    faces, fl = [], []
    for layer in (0, 1, 2):
        for (i, j) in cells:
            corners = [(i, j), (i + 1, j), (i + 1, j + 1), (i, j + 1)]
            if layer:
                inside = [front_in(layer, a, b) for a, b in corners]
                if sum(inside) < 3:
                    continue
                corners = [c for c, ok in zip(corners, inside) if ok]
            ids = [get(layer, a, b) for a, b in corners]
            # (i,j)->(i+1,j)->(i+1,j+1)->(i,j+1): x right, z down. Seen from -Y (front)
            # that is clockwise, so the normal points +Y: right for the back layer.
            if layer:
                ids = ids[::-1]
            faces.append(tuple(ids))
            fl.append(layer)
    meta = np.array(meta)
    n = len(meta)
    L, Ii, Jj = meta[:, 0], meta[:, 1], meta[:, 2]
    X = Ii * h
    Z = np.array([zrow(i, j) for i, j in zip(Ii, Jj)])
    isj = np.array([joined(i, j) for i, j in zip(Ii, Jj)])

    # snap front-edge vertices of the front layers onto the exact edge line
    for k in range(n):
        if L[k] == 0:
            continue
        i, j = Ii[k], Jj[k]
        e = edge_L(Z[k])
        if L[k] == 1 and not front_in(1, i - 1, j):
            X[k] = e
        if L[k] == 2 and not front_in(2, i + 1, j):
            X[k] = -e

    # ---- ray casting: body front / back surface at every lattice point ------------
    yfront = np.full(n, np.nan)
    yback = np.full(n, np.nan)
    for k in range(n):
        o = Vector((X[k], -1.0, Z[k]))
        hit = bvh.ray_cast(o, Vector((0, 1, 0)))
        if hit[0] is not None:
            yfront[k] = hit[0][1]
            hb = bvh.ray_cast(Vector((X[k], 1.0, Z[k])), Vector((0, -1, 0)))
            yback[k] = hb[0][1] if hb[0] is not None else hit[0][1]

    ax = np.abs(X)
    # centre line: torso (per height) and arm
    cen = (yfront + yback) / 2
    ok_t = (ax < 0.08) & ~np.isnan(cen)
    zq = np.round(Z / h).astype(int)
    yc_t_tab = {}
    for zz in np.unique(zq):
        m = ok_t & (zq == zz)
        if m.any():
            yc_t_tab[zz] = float(np.median(cen[m]))
    keys = np.array(sorted(yc_t_tab))
    vals = _smooth1d(np.array([yc_t_tab[k] for k in keys]), 9)
    yc_t = np.interp(zq, keys, vals)
    yc_s = float(sh[1])
    w_s = _smoothstep((ax - 0.10) / (W + 0.03 - 0.10))
    yc = (1 - w_s) * yc_t + w_s * yc_s

    in_obi = (Z > obi_lo) & (Z < obi_hi) & (ax < W + 1e-6)
    ease = np.where(in_obi, p["obi_ease"], p["ease"])
    Treq = np.where(np.isnan(yfront), 0.0,
                    np.maximum(yc - yfront, yback - yc) + ease)
    Treq = np.nan_to_num(Treq)
    # dilate over lattice neighbours (per layer lattice, by key)
    key2k = {}
    for k in range(n):
        key2k.setdefault((int(Ii[k]), int(Jj[k])), []).append(k)
    Td = Treq.copy()
    for k in range(n):
        i, j = int(Ii[k]), int(Jj[k])
        m = Treq[k]
        for di in (-1, 0, 1):
            for dj in (-1, 0, 1):
                for kk in key2k.get((i + di, j + dj), ()):
                    m = max(m, Treq[kk])
        Td[k] = m
    Treq = Td

    # torso drape profile TT(z): peak half-depth per height, hanging straight down
    sp = np.clip(1 - (ax / W) ** 3, 0, 1) ** (1 / 3)
    m_t = (ax < 0.9 * W)
    tt_tab = {}
    for zz in np.unique(zq):
        m = m_t & (zq == zz)
        if m.any():
            tt_tab[zz] = float((Treq[m] / np.maximum(sp[m], 0.3)).max())
    tk = np.array(sorted(tt_tab))
    tv = np.array([tt_tab[k] for k in tk])
    zt = tk * h
    hung = tv.copy()
    for a in range(len(tk)):
        z = zt[a]
        if obi_lo < z < obi_hi:
            continue
        if z <= obi_lo:
            # the skirt hangs straight from the hips, narrowing a little to the hem
            sel = (zt >= z) & (zt <= obi_lo)
        else:
            sel = (zt >= z) & (zt <= z + 0.15)
        hung[a] = tv[sel].max()
    taper = 1.0 - 0.12 * np.clip((obi_lo - 0.1 - zt) / (obi_lo - 0.1 - p["hem_z"]), 0, 1)
    hung = _smooth1d(hung * taper, 3)
    TT = np.interp(zq, tk, hung)
    T_torso = TT * sp

    # sleeve drape: arm half-thickness, narrowing towards the bottom of the tamoto
    m_arm = (ax > W + h) & (np.abs(Z - arm_c_z) < 0.03)
    TA = float(Treq[m_arm].max()) if m_arm.any() else 0.07
    z_sb = z_ref - J_s * h
    T_sleeve = TA * (0.45 + 0.55 * np.clip((Z - z_sb) / (arm_c_z - z_sb), 0, 1))
    T_shape = (1 - w_s) * T_torso + w_s * T_sleeve

    # falloff to zero thickness at the shared seams
    J = np.nonzero(isj)[0]
    P2 = np.stack([X, Z], 1)
    d = np.full(n, 1e9)
    for s in range(0, len(J), 512):
        q = P2[J[s:s + 512]]
        dd = np.sqrt(((P2[:, None, :] - q[None, :, :]) ** 2).sum(-1)).min(1)
        d = np.minimum(d, dd)
    f = np.sqrt(np.clip(d / 0.05, 0, 1))
    T = np.maximum(Treq, T_shape * f)
    T[isj] = 0.0

    Y = np.where(L == 0, yc + T, yc - T)
    # outer front panel over the inner one in the overlap zone
    gap = p["layer_gap"] * _smoothstep((0.17 - X) / 0.08)
    Y = np.where(L == 1, Y - gap, Y)
    verts = np.stack([X, Y, Z], 1)

    # ---- regions, materials, pin group ---------------------------------------------
    region = np.where(ax > W + 0.5 * h, np.sign(X), 0).astype(int)
    # eri: along the back neckline and the front edges down to the obi
    # eri_side: how far inside the band's inner edge (metres; continuous, so that the colour
    # edge can run straight across the faces instead of along them)
    eri_side = np.full(n, -p["eri_width"])
    back = (L == 0) & (ax < xn + 0.03) & ~isj
    eri_side[back] = p["eri_width"] - Jj[back] * h
    for k in range(n):
        if L[k] == 0 or Z[k] < obi_lo:
            continue
        e = edge_L(Z[k])
        # distance to the edge line (slanted above the obi)
        dx = (X[k] - e) if L[k] == 1 else (-X[k] - e)
        slope = (xn + p["overlap"]) / max(z_vtop - z_vbot, 1e-6)
        if Z[k] > z_vbot:
            dx = dx / math.sqrt(1 + slope * slope)
        eri_side[k] = p["eri_width"] - dx
    eri = eri_side > 0
    pin = (in_obi | eri).astype(float)

    face_mat = []
    for fc in faces:
        fc = list(fc)
        if in_obi[fc].sum() >= len(fc) - 1:
            face_mat.append(1)
        elif eri[fc].sum() >= len(fc) - 1:
            face_mat.append(2)
        else:
            face_mat.append(0)

    km = Kimono()
    km.verts = verts
    km.faces = faces
    km.face_mat = np.array(face_mat)
    km.pin = pin
    km.eri_side = eri_side
    km.layer = L
    km.lattice = meta[:, 1:]
    km.region = region
    km.info = dict(W=W, X_out=X_out, z_ref=z_ref, z_waist=z_waist, obi=(obi_lo, obi_hi),
                   z_neckbase=z_neckbase, arm_c=[float(c) for c in sh], J_t=J_t, J_s=J_s, h=h, n_verts=n, n_faces=len(faces))
    return km


# ---------------------------------------------------------------------------------
# Skinning and driving-joint regions
# ---------------------------------------------------------------------------------
ARM_CHAIN = {
    "Left": ["LeftArm", "LeftForeArm", "LeftHand", "LThumb", "LeftFingerBase", "LeftHandFinger1"],
    "Right": ["RightArm", "RightForeArm", "RightHand", "RThumb", "RightFingerBase",
              "RightHandFinger1"],
}
REGIONS = {  # group name -> (side, first bone of "this bone and outward")
    "ShoulderLeft": ("Left", "LeftArm"),
    "ShoulderRight": ("Right", "RightArm"),
    "ElbowLeft": ("Left", "LeftForeArm"),
    "ElbowRight": ("Right", "RightForeArm"),
}


def _adjacency(n, faces):
    nb = [set() for _ in range(n)]
    for f in faces:
        for a in range(len(f)):
            u, v = f[a], f[(a + 1) % len(f)]
            nb[u].add(v)
            nb[v].add(u)
    rows = np.concatenate([np.full(len(s), i) for i, s in enumerate(nb)])
    cols = np.concatenate([np.array(sorted(s), dtype=int) for s in nb])
    return rows, cols


def _smooth_weights(W, rows, cols, iters, alpha=0.5):
    n = W.shape[0]
    deg = np.bincount(rows, minlength=n).astype(float)
    deg[deg == 0] = 1
    for _ in range(iters):
        acc = np.zeros_like(W)
        np.add.at(acc, rows, W[cols])
        W = (1 - alpha) * W + alpha * acc / deg[:, None]
    return W


# Below the knee the skirt hangs from the thigh: it never follows a shin or a foot.
LOWER_LEG = {"LeftUpLeg": ("LeftLeg", "LeftFoot", "LeftToeBase"),
             "RightUpLeg": ("RightLeg", "RightFoot", "RightToeBase")}


def thighs_for_shins(W, bones):
    """``W`` with every lower-leg bone's weight moved onto its thigh."""
    W = W.copy()
    for thigh, lower in LOWER_LEG.items():
        for bone in lower:
            W[:, bones.index(thigh)] += W[:, bones.index(bone)]
            W[:, bones.index(bone)] = 0
    return W


def skin_weights(km, body_obj, bones, body_W):
    """Per-vertex bone weights for the kimono (n, len(bones)).

    Torso/obi vertices: nearest body-surface points (torso only, 8 nearest, inverse
    distance).  Sleeve vertices: the arm at the same X (the sleeve follows the arm
    bones, the tamoto included).  The skirt takes the body's weights like the torso, so a leg
    stepping forward carries the panel in front of it and the middle between the legs goes half
    way (on the hips alone the leg went through it), but the thighs' in place of the shins'
    and feet's (``thighs_for_shins``).
    """
    from mathutils.kdtree import KDTree

    bco = np.array([v.co[:] for v in body_obj.data.vertices])
    sh_x = 0.16
    V = km.verts
    n = len(V)
    W = np.zeros((n, len(bones)))
    torso_idx = np.nonzero(np.abs(bco[:, 0]) < sh_x)[0]
    kd_t = KDTree(len(torso_idx))
    for k, i in enumerate(torso_idx):
        kd_t.insert(bco[i], k)
    kd_t.balance()
    arm_trees = {}
    for sgn in (1, -1):
        idx = np.nonzero(sgn * bco[:, 0] > sh_x)[0]
        kd = KDTree(len(idx))
        for k, i in enumerate(idx):
            kd.insert(bco[i], k)
        kd.balance()
        arm_trees[sgn] = (kd, idx)
    arm_c = km.info["arm_c"]
    for k in range(n):
        x, y, z = V[k]
        if km.region[k] != 0:
            kd, idx = arm_trees[int(km.region[k])]
            q = (x, arm_c[1], arm_c[2])
            res = kd.find_n(q, 6)
            ii = [idx[r[1]] for r in res]
        else:
            res = kd_t.find_n((x, y, z), 8)
            ii = [torso_idx[r[1]] for r in res]
        d = np.array([max(r[2], 1e-4) for r in res])
        w = 1 / d
        W[k] = (body_W[ii] * w[:, None]).sum(0) / w.sum()
    W = thighs_for_shins(W, bones)
    rows, cols = _adjacency(n, km.faces)
    W = _smooth_weights(W, rows, cols, 12)
    # the garment never follows the head; the pinned collar and obi never follow the arms
    # (they are held by the spine, a pinned vertex moving with an arm would tear the cloth)
    W[:, bones.index("Neck1")] += W[:, bones.index("Head")]
    W[:, bones.index("Head")] = 0
    arm_cols = [bones.index(b) for side in ARM_CHAIN.values() for b in side]
    pinned = km.pin > 0
    moved = W[np.ix_(pinned, arm_cols)].sum(1)
    W[np.ix_(pinned, arm_cols)] = 0
    W[pinned, bones.index("Spine1")] += moved
    # keep 4 largest influences, normalise
    order = np.argsort(-W, axis=1)
    keep = np.zeros_like(W, dtype=bool)
    np.put_along_axis(keep, order[:, :4], True, axis=1)
    W = np.where(keep & (W > 1e-3), W, 0)
    W /= W.sum(1, keepdims=True)
    return W


def region_weights(km, bones, W):
    """ShoulderX = upper arm and outward, ElbowX = forearm and outward (raw sums of the
    skin weights), then normalised where they overlap so that the four sum to <= 1."""
    raw = {}
    for g, (side, first) in REGIONS.items():
        chain = ARM_CHAIN[side]
        sel = chain[chain.index(first):]
        raw[g] = W[:, [bones.index(b) for b in sel]].sum(1)
    out = {}
    for side in ("Left", "Right"):
        s, e = raw["Shoulder" + side], raw["Elbow" + side]
        tot = np.maximum(s + e, 1.0)
        out["Shoulder" + side] = s / tot
        out["Elbow" + side] = e / tot
    total = sum(out.values())
    scale = np.where(total > 1.0, 1.0 / np.maximum(total, 1e-12), 1.0)
    return {g: np.clip(v * scale, 0.0, 1.0) for g, v in out.items()}
