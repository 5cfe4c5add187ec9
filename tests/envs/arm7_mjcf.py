"""A 7-hinge arm MJCF written as text, for the µSim body tests (a body named hand, no hand site)."""


def arm7_xml(heads: int = 2, extra_heads: int = 0) -> str:
    """A 7-hinge arm hanging along -z: 3 shoulder hinges, elbow, forearm rotation, 2 wrist hinges;
    every joint crossed by muscle pairs (``heads`` muscles each, one more for the first
    ``extra_heads`` of its 16 muscles: 2 and 7 give the 39 of P2's macaque arm) on spatial
    tendons with a via site; the end body is named ``hand`` and no site is."""
    r = 0.03
    chain = """
    <body name="humerus" pos="0 0 0">
      <joint name="sh_abd" axis="1 0 0" range="-1.5 1.5"/>
      <joint name="sh_flex" axis="0 1 0" range="-1.5 2.5"/>
      <joint name="sh_rot" axis="0 0 1" range="-1.2 1.2"/>
      <geom type="capsule" fromto="0 0 0 0 0 -0.3" size="0.02" mass="1"/>
      {humerus}
      <body name="ulna" pos="0 0 -0.3">
        <joint name="elbow" axis="0 1 0" range="-2.4 0"/>
        <geom type="capsule" fromto="0 0 0 0 0 -0.25" size="0.015" mass="0.6"/>
        {ulna}
        <body name="radius" pos="0 0 0">
          <joint name="pro_sup" axis="0 0 1" range="-1.4 1.4"/>
          <geom type="sphere" size="0.01" mass="0.1"/>
          {radius}
          <body name="carpus" pos="0 0 -0.25">
            <joint name="wrist_flex" axis="0 1 0" range="-1 1"/>
            <geom type="sphere" size="0.01" mass="0.05"/>
            {carpus}
            <body name="hand" pos="0 0 0">
              <joint name="wrist_dev" axis="1 0 0" range="-0.4 0.4"/>
              <geom type="box" size="0.03 0.01 0.04" pos="0 0 -0.04" mass="0.3"/>
              {hand}
            </body>
          </body>
        </body>
      </body>
    </body>"""
    sites = {b: [] for b in ("thorax", "humerus", "ulna", "radius", "carpus", "hand")}
    tendons, muscles, groups = [], [], []

    def muscle(name, path):
        groups.append(name)
        for h in range(heads + (len(groups) <= extra_heads)):
            names = []
            for k, (body, (x, y, z)) in enumerate(path):
                site = f"{name}{h}_{k}"
                scale = 1.0 + 0.25 * h  # each head a little farther from the joint
                sites[body].append(f'<site name="{site}" pos="{x * scale:.4f} {y * scale:.4f} '
                                   f'{z:.4f}" size="0.003"/>')
                names.append(f'<site site="{site}"/>')
            tendons.append(f'<spatial name="{name}{h}">{"".join(names)}</spatial>')
            muscles.append(f'<muscle name="{name}{h}" tendon="{name}{h}" force="{200 / (1 + h)}"/>')

    # shoulder: flexor/extensor (about y: offset in x), abductor/adductor (about x: in y), rotators
    for name, (x, y) in {"flex": (r, 0), "ext": (-r, 0), "abd": (0, r), "add": (0, -r)}.items():
        muscle(f"sh_{name}", [("thorax", (x, y, 0.06)), ("humerus", (x, y, -0.03)),
                              ("humerus", (x, y, -0.12))])
    for name, y in {"rot_in": r, "rot_out": -r}.items():
        muscle(f"sh_{name}", [("thorax", (r, 0, 0.03)), ("humerus", (0, y, -0.08))])
    # elbow, and two biarticulars across shoulder and elbow
    for name, x in {"flex": r, "ext": -r}.items():
        muscle(f"el_{name}", [("humerus", (x, 0, -0.15)), ("humerus", (x, 0, -0.28)),
                              ("ulna", (x, 0, -0.05))])
        muscle(f"bi_{name}", [("thorax", (x, 0, 0.02)), ("humerus", (x, 0, -0.2)),
                              ("ulna", (x, 0, -0.06))])
    for name, y in {"pro": r, "sup": -r}.items():
        muscle(name, [("ulna", (r, 0, -0.1)), ("radius", (0, y, -0.15))])
    # wrist: flexor/extensor (about y), radial/ulnar deviators (about x)
    for name, (x, y) in {"wr_flex": (r, 0), "wr_ext": (-r, 0), "wr_rad": (0, r),
                         "wr_uln": (0, -r)}.items():
        muscle(name, [("radius", (x, y, -0.15)), ("carpus", (x, y, 0.005)),
                      ("hand", (x, y, -0.03))])
    body = chain.format(**{b: "\n".join(s) for b, s in sites.items() if b != "thorax"})
    return f"""<mujoco model="arm7">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.002"/>
  <default><geom contype="0" conaffinity="0"/><joint damping="0.2" armature="0.01"/></default>
  <worldbody>
    <body name="thorax" pos="0 0 1">
      <geom type="box" size="0.05 0.05 0.1" pos="0 0 0.1" mass="5"/>
      {"".join(sites["thorax"])}
      {body}
    </body>
  </worldbody>
  <tendon>{"".join(tendons)}</tendon>
  <actuator>{"".join(muscles)}</actuator>
</mujoco>"""
