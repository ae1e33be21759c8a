"""The particle faster than the jet (g6_a75_rp0.42mm, 40 um): its speed, the fastest water's
speed anywhere, and the water's force on it, against time, from `kerf play --csv`.

    kerf study scenes/awj/study.ron --set 'ResolutionScale(2.0)' --case g6_a75_rp0.42mm --rerun --out runs/fast
    kerf play runs/fast/cases/g6_a75_rp0.42mm.mcap --csv runs/fast/stats.csv
    python3 docs/shapes/faster_than_jet.py runs/fast/stats.csv

Writes faster_than_jet_40um.csv (the columns charted) and faster_than_jet.png beside this
script. Headless (Agg); matplotlib's bundled DejaVu font, no system fonts.
"""
import csv
import math
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

JET_SPEED_M_S = 720.4
here = os.path.dirname(os.path.abspath(__file__))


def number(row, key):
    v = row.get(key, "")
    return float(v) if v not in ("", None) else 0.0


rows = list(csv.DictReader(open(sys.argv[1])))
out = []
for r in rows:
    vx, vy = number(r, "abrasive.velocity_m_s[0]"), number(r, "abrasive.velocity_m_s[1]")
    fx, fy = number(r, "abrasive/jet.force_on_first_n[0]"), number(r, "abrasive/jet.force_on_first_n[1]")
    out.append({
        "time_us": 1e6 * number(r, "time_s"),
        "particle_speed_m_s": math.hypot(vx, vy),
        "particle_vx_m_s": vx,
        "particle_vy_m_s": vy,
        "fastest_water_m_s": number(r, "jet.max_speed_m_s"),
        "water_force_x_n": fx,
        "water_force_y_n": fy,
        "plate_contact_n": number(r, "workpiece/abrasive.normal_force_n"),
    })
with open(os.path.join(here, "faster_than_jet_40um.csv"), "w", newline="") as f:
    w = csv.DictWriter(f, fieldnames=list(out[0].keys()))
    w.writeheader()
    w.writerows(out)

t = [o["time_us"] for o in out]
fig, (a, b) = plt.subplots(2, 1, figsize=(8, 7), sharex=True)
a.plot(t, [o["particle_speed_m_s"] for o in out], label="particle speed")
a.plot(t, [o["particle_vx_m_s"] for o in out], label="particle velocity along the plate (x)")
a.plot(t, [o["fastest_water_m_s"] for o in out], label="fastest water, anywhere")
a.axhline(JET_SPEED_M_S, color="k", ls="--", lw=1, label="jet speed, 720.4 m/s")
a.set_ylabel("speed (m/s)")
a.legend(fontsize=8, loc="lower right")
a.set_title("Trapezoidal prism, 75 deg, R_p 0.42 mm, 40 um, jet starting at t = 0")
b.plot(t, [o["water_force_x_n"] for o in out], label="water on particle, x (along the plate)")
b.plot(t, [o["water_force_y_n"] for o in out], label="water on particle, y (up)")
b.plot(t, [o["plate_contact_n"] for o in out], label="plate on particle (normal)")
b.set_xlabel("time (us)")
b.set_ylabel("force (N)")
b.legend(fontsize=8)
fig.tight_layout()
fig.savefig(os.path.join(here, "faster_than_jet.png"), dpi=110)
