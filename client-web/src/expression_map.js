// The blendshape name → expression table of the VMC input (mocap::default_expression_map, printed
// by `splatcast-publish --print-expression-map`), for the page's face tracker: one mapping for both
// inputs. A copy, checked equal to the C++ table's output by tests/web/unit.test.mjs; regenerate
// it with `build/release/bin/splatcast-publish --print-expression-map` when the table changes.
// e0 mouth open, e1 smile, e2 lips rounded, e3 brows up (negative: down), e4 lips stretched,
// e5 eyes closed.
export const DEFAULT_EXPRESSION_MAP = {
  version: 1,
  map: {
    a: { 0: 2.0 }, aa: { 0: 2.0 }, jawopen: { 0: 2.0 },
    i: { 4: 1.5 }, ih: { 4: 1.5 },
    u: { 2: 1.5 }, ou: { 2: 1.5 }, mouthpucker: { 2: 1.5 },
    e: { 4: 1.0, 0: 0.8 }, ee: { 4: 1.0, 0: 0.8 },
    o: { 0: 1.2, 2: 1.0 }, oh: { 0: 1.2, 2: 1.0 }, mouthfunnel: { 0: 1.2, 2: 1.0 },
    joy: { 1: 2.0 }, happy: { 1: 2.0 },
    fun: { 1: 1.0 }, relaxed: { 1: 1.0 },
    mouthsmileleft: { 1: 1.0 }, mouthsmileright: { 1: 1.0 },
    angry: { 3: -1.5 }, browdownleft: { 3: -1.5 }, browdownright: { 3: -1.5 },
    sorrow: { 3: 1.0, 1: -1.0 }, sad: { 3: 1.0, 1: -1.0 },
    surprised: { 3: 1.5, 0: 0.8 },
    browinnerup: { 3: 1.0 },
    blink: { 5: 1.5 },
    blink_l: { 5: 0.75 }, blinkleft: { 5: 0.75 }, eyeblinkleft: { 5: 0.75 },
    blink_r: { 5: 0.75 }, blinkright: { 5: 0.75 }, eyeblinkright: { 5: 0.75 },
  },
};
