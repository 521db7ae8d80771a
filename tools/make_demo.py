#!/usr/bin/env python3
"""Writes the bundled demo animation, assets/demo.fap and assets/demo.bap (authored for
fbaview; CC0). Run from the repository root: python3 tools/make_demo.py

3 s at 25 fps. Face: speech-like viseme changes (FAP 1) with matching jaw and lip motion,
a joy expression (FAP 2) fading in, a blink, eyebrows raised on the greeting. Body: the right
arm lifts and waves (shoulder abduction, elbow flexion, wrist pivot), a small head nod."""
import math

FPS = 25
FRAMES = 75

def fap_frames():
    # viseme sequence: (start frame, viseme) for "hello there"
    visemes = [(0, 0), (6, 11), (12, 8), (18, 13), (26, 0), (34, 3), (40, 11), (46, 9), (54, 0)]
    low = [3, 4, 5, 12, 13, 19, 20, 31, 32, 33, 34]  # FAP numbers written every frame
    out = []
    for f in range(FRAMES):
        t = f / FPS
        v1 = max(v for s, v in visemes if s <= f)
        nxt = [v for s, v in visemes if s > f]
        v2 = nxt[0] if nxt else 0
        start = max(s for s, v in visemes if s <= f)
        end = min([s for s, v in visemes if s > f] + [FRAMES])
        blend = round(63 * (1 - (f - start) / max(1, end - start)))
        intensity = min(63, round(63 * t / 2.0))
        speaking = v1 != 0
        jaw = round(220 * abs(math.sin(math.pi * (f - start) / max(1, end - start)))) if speaking else 0
        smile = round(120 * min(1.0, t / 2.0))
        blink = 1024 if f in (50, 51, 52) else 0
        brow = round(150 * math.sin(math.pi * min(1.0, t / 1.2)))
        vals = {3: jaw, 4: -jaw // 8, 5: -jaw // 6, 12: smile, 13: smile, 19: blink, 20: blink,
                31: brow, 32: brow, 33: brow, 34: brow}
        mask = [0] * 68
        mask[0] = mask[1] = 1
        for n in low:
            mask[n - 1] = 1
        line = [f, v1, v2, blend, 0, 1, intensity, 0, 0, 0, 0] + [vals[n] for n in low]
        out.append((mask, line))
    return out

def bap_frames():
    # BAP numbers: 35 r_shoulder_abduct, 39 r_elbow_flexion, 45 r_wrist_pivot, 50 skullbase_tilt
    used = [35, 39, 45, 50]
    out = []
    for f in range(FRAMES):
        t = f / FPS
        lift = min(1.0, t / 0.8)
        wave = math.sin(2 * math.pi * 1.5 * max(0.0, t - 0.8)) if t > 0.8 else 0.0
        vals = {35: round(-130000 * lift), 39: round(110000 * lift + 25000 * wave),
                45: round(30000 * wave), 50: round(8000 * math.sin(2 * math.pi * t / 3))}
        mask = [0] * 186
        for n in used:
            mask[n - 1] = 1
        out.append((mask, [f] + [vals[n] for n in used]))
    return out

def write(path, version, name, frames):
    with open(path, "w", newline="\n") as fh:
        fh.write(f"# fbaview demo animation (CC0), written by tools/make_demo.py\n")
        fh.write(f"{version} {name} {FPS} {len(frames)}\n")
        for mask, line in frames:
            fh.write(" ".join(map(str, mask)) + "\n")
            fh.write(" ".join(map(str, line)) + "\n")

write("assets/demo.fap", "2.1", "fbaview_demo", fap_frames())
write("assets/demo.bap", "3.1", "fbaview_demo", bap_frames())
