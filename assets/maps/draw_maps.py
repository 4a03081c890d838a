#!/usr/bin/env python3
"""Draws the bundled occupancy maps (PGM + map_server YAML, 5 cm cells), as map_saver
writes them: 0 occupied, 254 free, 205 unknown. Standard library only; deterministic.

    python3 assets/maps/draw_maps.py      # rewrites assets/maps/*.pgm and *.yaml

Each map is drawn in metres on a canvas whose lower-left corner is the YAML's origin.
"""
import os
import random

RES = 0.05
OCC, FREE, UNK = 0, 254, 205
HERE = os.path.dirname(os.path.abspath(__file__))


class Canvas:
    def __init__(self, width_m, height_m, origin, fill):
        self.w = round(width_m / RES)
        self.h = round(height_m / RES)
        self.origin = origin
        self.px = [[fill] * self.w for _ in range(self.h)]  # row 0 = bottom

    def rect(self, x0, y0, x1, y1, value):
        """Fills the cells whose centres lie in [x0, x1] x [y0, y1] (map metres)."""
        for r in range(self.h):
            y = (r + 0.5) * RES
            if not (y0 <= y <= y1):
                continue
            for c in range(self.w):
                x = (c + 0.5) * RES
                if x0 <= x <= x1:
                    self.px[r][c] = value

    def band(self, x0, y0, x1, y1, width, value):
        """Fills the cells whose centres lie within width/2 of the segment (x0,y0)-(x1,y1)."""
        dx, dy = x1 - x0, y1 - y0
        l2 = dx * dx + dy * dy
        for r in range(self.h):
            y = (r + 0.5) * RES
            for c in range(self.w):
                x = (c + 0.5) * RES
                t = max(0.0, min(1.0, ((x - x0) * dx + (y - y0) * dy) / l2))
                if (x - x0 - t * dx) ** 2 + (y - y0 - t * dy) ** 2 <= (width / 2) ** 2:
                    self.px[r][c] = value

    def blob(self, cx, cy, radius, value, rng, lobes=7):
        """An irregular blob: a circle with a random bumpy radius."""
        import math
        amps = [rng.uniform(-0.35, 0.35) for _ in range(lobes)]
        phases = [rng.uniform(0, 2 * math.pi) for _ in range(lobes)]
        for r in range(self.h):
            y = (r + 0.5) * RES
            if abs(y - cy) > 1.5 * radius:
                continue
            for c in range(self.w):
                x = (c + 0.5) * RES
                if abs(x - cx) > 1.5 * radius:
                    continue
                a = math.atan2(y - cy, x - cx)
                rr = radius * (1 + sum(am * math.cos((k + 1) * a + ph) / (k + 1)
                                       for k, (am, ph) in enumerate(zip(amps, phases))))
                if math.hypot(x - cx, y - cy) <= rr:
                    self.px[r][c] = value

    def save(self, name, comment):
        with open(os.path.join(HERE, name + ".pgm"), "wb") as f:
            f.write(f"P5\n# {comment}\n{self.w} {self.h}\n255\n".encode())
            for r in reversed(range(self.h)):
                f.write(bytes(self.px[r]))
        ox, oy = self.origin
        with open(os.path.join(HERE, name + ".yaml"), "w") as f:
            f.write(f"image: {name}.pgm\nresolution: {RES}\norigin: [{ox}, {oy}, 0.0]\n"
                    "negate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n")


def office():
    """A floor 20 x 12 m: rooms off a 1.2 m corridor that narrows to 0.7 m, a 0.7 m
    corridor north at its east end; 0.1 m walls, 0.8 m doors, desks; unknown outside.
    The east room opens onto the narrow corridor through a 0.35 m door (too tight to
    turn into) and onto its west neighbour through a 0.9 m one."""
    m = Canvas(20.0, 12.0, (-1.0, -1.0), UNK)
    m.rect(0.9, 0.9, 19.1, 11.1, OCC)            # the building's shell
    m.rect(1.0, 1.0, 14.9, 4.9, FREE)            # south rooms
    m.rect(1.0, 5.0, 15.0, 6.2, FREE)            # main corridor, 1.2 m
    m.rect(15.0, 5.25, 19.0, 5.95, FREE)         # narrowing to 0.7 m
    m.rect(18.3, 5.25, 19.0, 11.0, FREE)         # north corridor, 0.7 m
    m.rect(1.0, 6.3, 15.0, 11.0, FREE)           # north rooms
    m.rect(15.0, 6.05, 18.2, 11.1, OCC)          # the block beside the north corridor
    m.rect(15.2, 1.0, 19.0, 4.9, FREE)           # the east room
    m.rect(16.0, 4.85, 16.35, 5.3, FREE)         # its 0.35 m door onto the narrow corridor
    m.rect(14.85, 2.0, 15.25, 2.9, FREE)         # its 0.9 m door to the room west of it
    for x in (4.9, 9.9):                         # south room walls
        m.rect(x, 1.0, x + 0.1, 4.9, OCC)
    for x in (7.9,):                             # north room wall
        m.rect(x, 6.3, x + 0.1, 11.0, OCC)
    m.rect(1.0, 4.9, 15.0, 5.0, OCC)             # corridor's south wall
    m.rect(1.0, 6.2, 15.0, 6.3, OCC)             # corridor's north wall
    for x0 in (3.0, 7.0, 12.0):                  # south doors, 0.8 m
        m.rect(x0, 4.85, x0 + 0.8, 5.05, FREE)
    for x0 in (5.0, 11.0):                       # north doors
        m.rect(x0, 6.15, x0 + 0.8, 6.35, FREE)
    for (x0, y0) in ((1.3, 1.3), (5.5, 1.3), (10.5, 1.3), (2.0, 8.0), (9.0, 8.5)):
        m.rect(x0, y0, x0 + 1.4, y0 + 0.7, OCC)  # desks
    m.save("office", "ameoba office floor: rooms, 0.8 m doors, a corridor narrowing 1.2 -> 0.7 m")


def rubble():
    """A rubble field 10 x 8 m: passages through collapsed material with bumpy sides;
    a 0.9 m passage turns into a 0.5 m one, which the prototype turns into only by
    folding (a rigid robot of its footprint cannot turn there at all). A shortcut, 0.42 m
    wide, branches off the entry passage at 0.6pi: too sharp a turn for that width, so a
    route through it is blocked and the long way round is the next-best."""
    rng = random.Random(7)
    m = Canvas(10.0, 8.0, (0.0, 0.0), OCC)
    m.rect(0.6, 0.8, 6.2, 1.7, FREE)             # entry passage, 0.9 m
    m.rect(5.7, 0.8, 6.2, 6.5, FREE)             # the narrow passage north, 0.5 m
    m.rect(1.5, 6.0, 6.2, 6.7, FREE)             # west along the top, 0.7 m
    m.rect(1.0, 5.0, 2.5, 7.5, FREE)             # a pocket at the end
    m.band(2.6, 1.25, 1.36, 5.05, 0.42, FREE)    # the shortcut, 0.42 m, at 0.6pi
    # Rubble: bumps into the passages' sides, away from where the robot must pass.
    for _ in range(14):
        x = rng.uniform(0.8, 5.0)
        side = rng.choice((0.8, 1.7))
        m.blob(x, side + (0.05 if side > 1 else -0.05), rng.uniform(0.08, 0.16), OCC, rng)
    for _ in range(8):
        y = rng.uniform(2.2, 5.5)
        m.blob(rng.choice((5.65, 6.25)), y, rng.uniform(0.05, 0.09), OCC, rng)
    for _ in range(25):                          # loose debris in the pocket's corners
        m.blob(rng.uniform(1.0, 1.3), rng.uniform(5.0, 7.5), 0.06, OCC, rng)
    m.save("rubble", "ameoba rubble field: a 0.9 m passage turning into a 0.5 m one")


def no_route():
    """Two rooms 8 x 6 m joined only by a 0.38 m corridor with a right-angle corner (the
    prototype's line configuration fits, no fold turns it) and a 0.12 m crack (narrower
    than the robot)."""
    m = Canvas(8.0, 6.0, (0.0, 0.0), OCC)
    m.rect(0.5, 0.5, 3.5, 5.5, FREE)             # west room
    m.rect(4.5, 0.5, 7.5, 5.5, FREE)             # east room
    m.rect(3.5, 1.31, 4.0, 1.69, FREE)           # corridor east out of the west room ...
    m.rect(3.62, 1.31, 4.0, 4.69, FREE)          # ... turning north, 0.38 m ...
    m.rect(3.62, 4.31, 4.5, 4.69, FREE)          # ... and east into the east room
    m.rect(3.5, 3.0, 4.5, 3.12, FREE)            # a crack through the wall
    m.save("no-route", "ameoba: two rooms joined only by a 0.38 m corridor and a crack")


def slam_lab():
    """A lab floor mapped the way a SLAM tool maps it: a laser (360 beams, 8 m range, 2 cm
    range noise) swept from poses along a walk through the rooms, each cell's log-odds
    updated per beam (free where beams pass, occupied where they end), then saved as
    map_saver does (thresholds 0.65 and 0.196). Unknown where no beam reached, ragged
    wall edges, a few spurious hits, walls seen from one side only."""
    import math
    rng = random.Random(11)
    truth = Canvas(14.0, 10.0, (-2.0, -3.0), FREE)
    truth.rect(0.0, 0.0, 14.0, 10.0, OCC)
    truth.rect(0.5, 4.0, 13.5, 5.2, FREE)        # the lab corridor, 1.2 m
    truth.rect(0.5, 0.5, 6.0, 3.9, FREE)         # the lab
    truth.rect(6.1, 0.5, 13.5, 3.9, FREE)        # the workshop
    truth.rect(9.0, 5.3, 13.5, 9.5, FREE)        # the office
    truth.rect(2.0, 3.85, 2.9, 4.05, FREE)       # doors, 0.9 m
    truth.rect(10.0, 3.85, 10.9, 4.05, FREE)
    truth.rect(11.5, 5.15, 12.4, 5.35, FREE)
    for (x0, y0, x1, y1) in ((1.0, 1.0, 2.2, 1.8), (3.5, 2.8, 5.5, 3.4), (7.0, 1.0, 8.5, 2.0),
                             (12.3, 8.0, 13.3, 9.2)):
        truth.rect(x0, y0, x1, y1, OCC)          # benches, a cabinet
    walk = [(1.5, 2.5), (2.45, 3.0), (2.45, 4.6), (5.0, 4.6), (8.0, 4.6), (10.45, 4.6),
            (10.45, 2.8), (12.0, 2.0), (10.45, 4.6), (11.95, 4.6), (11.95, 6.5), (11.0, 8.0)]
    pts = []
    for (a, b) in zip(walk, walk[1:]):
        n = max(1, int(math.hypot(b[0] - a[0], b[1] - a[1]) / 0.5))
        pts += [(a[0] + (b[0] - a[0]) * k / n, a[1] + (b[1] - a[1]) * k / n) for k in range(n)]
    lo = [[0.0] * truth.w for _ in range(truth.h)]
    def cell(x, y):
        return int(y / RES), int(x / RES)
    for (px, py) in pts:
        for k in range(360):
            a = math.radians(k + rng.uniform(-0.3, 0.3))
            dx, dy = math.cos(a), math.sin(a)
            t = 0.0
            while t < 8.0:
                r, c = cell(px + t * dx, py + t * dy)
                if not (0 <= r < truth.h and 0 <= c < truth.w):
                    break
                if truth.px[r][c] == OCC:
                    t += rng.gauss(0.0, 0.02)
                    r, c = cell(px + t * dx, py + t * dy)
                    if 0 <= r < truth.h and 0 <= c < truth.w:
                        lo[r][c] += 0.9
                    break
                lo[r][c] -= 0.4
                t += 0.5 * RES
    m = Canvas(14.0, 10.0, (-2.0, -3.0), UNK)
    for r in range(m.h):
        for c in range(m.w):
            if lo[r][c] == 0.0:
                continue
            p = 1.0 / (1.0 + math.exp(-lo[r][c]))
            m.px[r][c] = OCC if p > 0.65 else FREE if p < 0.25 else UNK
    for _ in range(12):                          # spurious hits: people, reflections
        r, c = rng.randrange(m.h), rng.randrange(m.w)
        if m.px[r][c] == FREE:
            m.px[r][c] = OCC
    m.save("lab-slam", "ameoba: a lab mapped by a simulated laser SLAM, saved as map_saver does")
    # The YAML in the order map_saver writes its keys.
    with open(os.path.join(HERE, "lab-slam.yaml"), "w") as f:
        f.write("image: lab-slam.pgm\nmode: trinary\nresolution: 0.05\norigin: [-2.0, -3.0, 0]\n"
                "negate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n")


if __name__ == "__main__":
    slam_lab()
    office()
    rubble()
    no_route()
