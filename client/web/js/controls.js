// Reading-room input on the canvas, the same as slabcast-view's: turns mouse, wheel, keys and touch
// into partial views. Changes are gathered and handed over at most once an animation frame, so a fast
// drag costs one command a frame, never a queue.
//
//   drag                 window/level (right = wider, down = higher level)
//   ctrl/alt/meta+drag   rotation            shift+drag or right drag: pan
//   wheel                slab position       shift+wheel: thickness    ctrl+wheel: zoom
//   touch: one finger window/level; two fingers pinch = zoom, move up/down = slab position

import { clampField } from './protocol.js';
// Generated from proto/interaction.json into the web root (cmake/InteractionConstants.cmake), as
// slabcast-view's InteractionConstants.hpp is: one source for how far a drag or a key moves.
import {
  PAN_EXTENT_MM_UNKNOWN,
  PARALLAX_STEP_DEG,
  ROTATION_DEG_PER_PX,
  SLAB_FAST_STEPS,
  THICKNESS_STEP,
  WINDOW_LEVEL_GAIN_PER_PX,
  WINDOW_WIDTH_GAIN_PER_PX,
  ZOOM_DRAG_GAIN_PER_PX,
  ZOOM_WHEEL_STEP,
} from './interaction.js';

const MODES = ['mip', 'minip', 'mean'];

export class InputController {
  /**
   * host: { view(), volume(), presets(), sendView(patch, preset), setStereo(mode), toggleSwap(),
   *         toggleReadout(), displayWidthPx() }
   */
  constructor(canvas, host) {
    this.canvas = canvas;
    this.host = host;
    this.pending = null;
    this.pendingPreset = null;
    this.frameRequested = false;
    this.drag = null;
    this.touches = new Map();
    this.install();
  }

  // The view as it will be once the pending patch is sent: successive events build on each other.
  current() {
    const v = this.host.view();
    if (!v || !this.pending) return v;
    return mergeDeep(v, this.pending);
  }

  change(patch, preset = null) {
    if (!this.host.view()) return;
    this.pending = this.pending ? mergeDeep(this.pending, patch) : patch;
    if (preset) this.pendingPreset = preset;
    if (!this.frameRequested) {
      this.frameRequested = true;
      requestAnimationFrame(() => this.flush());
    }
  }

  flush() {
    this.frameRequested = false;
    if (!this.pending && !this.pendingPreset) return;
    const patch = this.pending || {};
    const preset = this.pendingPreset;
    this.pending = null;
    this.pendingPreset = null;
    this.host.sendView(patch, preset);
  }

  sliceMm() {
    const v = this.host.volume();
    return v && v.spacing_mm ? v.spacing_mm[2] : 1;
  }

  thickness(view) {
    return view.slab.thickness_mm ?? this.sliceMm();
  }

  // Millimetres on the screen plane per canvas pixel (for pan).
  mmPerPixel(view) {
    const v = this.host.volume();
    // A catalogue volume not yet loaded is listed without dims (PROTOCOL.md, hello).
    const extent = v && v.dims ? Math.max(v.dims[0] * v.spacing_mm[0], v.dims[1] * v.spacing_mm[1]) : PAN_EXTENT_MM_UNKNOWN;
    return extent / view.zoom / Math.max(1, this.host.displayWidthPx());
  }

  windowLevel(dx, dy) {
    const v = this.current();
    const width = clampField('window.width', v.window.width * Math.exp(dx * WINDOW_WIDTH_GAIN_PER_PX));
    const level = clampField('window.level', v.window.level + dy * Math.max(1, v.window.width) * WINDOW_LEVEL_GAIN_PER_PX);
    this.change({ window: { level, width } });
  }

  rotate(dx, dy) {
    const v = this.current();
    this.change({ rotation: { x_deg: v.rotation.x_deg + dy * ROTATION_DEG_PER_PX, y_deg: v.rotation.y_deg + dx * ROTATION_DEG_PER_PX } });
  }

  pan(dx, dy) {
    const v = this.current();
    const mm = this.mmPerPixel(v);
    this.change({ pan_mm: [clampField('pan_mm', v.pan_mm[0] - dx * mm), clampField('pan_mm', v.pan_mm[1] - dy * mm)] });
  }

  slab(steps) {
    const v = this.current();
    this.change({ slab: { center_mm: clampField('slab.center_mm', v.slab.center_mm + steps * this.sliceMm()) } });
  }

  thicken(steps) {
    const v = this.current();
    const t = clampField('slab.thickness_mm', this.thickness(v) * Math.pow(THICKNESS_STEP, steps));
    this.change({ slab: { thickness_mm: t } });
  }

  zoomBy(factor) {
    const v = this.current();
    this.change({ zoom: clampField('zoom', v.zoom * factor) });
  }

  install() {
    const c = this.canvas;
    c.addEventListener('contextmenu', (e) => e.preventDefault());
    c.addEventListener('pointerdown', (e) => {
      if (e.pointerType === 'touch') return;
      c.setPointerCapture(e.pointerId);
      let kind = 'window';
      if (e.button === 2 || e.shiftKey) kind = 'pan';
      else if (e.button === 1) kind = 'zoom';
      else if (e.ctrlKey || e.altKey || e.metaKey) kind = 'rotate';
      this.drag = { kind, x: e.clientX, y: e.clientY };
      e.preventDefault();
    });
    c.addEventListener('pointermove', (e) => {
      if (!this.drag || e.pointerType === 'touch') return;
      const dx = e.clientX - this.drag.x;
      const dy = e.clientY - this.drag.y;
      this.drag.x = e.clientX;
      this.drag.y = e.clientY;
      if (dx === 0 && dy === 0) return;
      if (this.drag.kind === 'window') this.windowLevel(dx, dy);
      else if (this.drag.kind === 'rotate') this.rotate(dx, dy);
      else if (this.drag.kind === 'pan') this.pan(dx, dy);
      else this.zoomBy(Math.exp(-dy * ZOOM_DRAG_GAIN_PER_PX));
    });
    const end = () => {
      this.drag = null;
    };
    c.addEventListener('pointerup', end);
    c.addEventListener('pointercancel', end);
    c.addEventListener(
      'wheel',
      (e) => {
        e.preventDefault();
        // Browsers turn shift+wheel into a horizontal scroll: take whichever axis moved.
        const delta = e.deltaY !== 0 ? e.deltaY : e.deltaX;
        const steps = Math.sign(delta) * Math.max(1, Math.round(Math.abs(delta) / 100));
        if (e.ctrlKey || e.metaKey) this.zoomBy(Math.pow(ZOOM_WHEEL_STEP, -steps));
        else if (e.shiftKey) this.thicken(steps);
        else this.slab(steps);
      },
      { passive: false },
    );
    c.addEventListener('touchstart', (e) => this.onTouch(e, 'start'), { passive: false });
    c.addEventListener('touchmove', (e) => this.onTouch(e, 'move'), { passive: false });
    c.addEventListener('touchend', (e) => this.onTouch(e, 'end'), { passive: false });
    c.addEventListener('touchcancel', (e) => this.onTouch(e, 'end'), { passive: false });
    window.addEventListener('keydown', (e) => this.onKey(e));
  }

  onTouch(e, phase) {
    e.preventDefault();
    const points = [...e.touches].map((t) => ({ x: t.clientX, y: t.clientY }));
    const last = this.lastTouches;
    if (phase === 'move' && last && points.length === last.length) {
      if (points.length === 1) {
        this.windowLevel(points[0].x - last[0].x, points[0].y - last[0].y);
      } else {
        const spread = (p) => Math.hypot(p[0].x - p[1].x, p[0].y - p[1].y);
        const middle = (p) => (p[0].y + p[1].y) / 2;
        const ratio = spread(points) / Math.max(1, spread(last));
        if (Math.abs(ratio - 1) > 0.002) this.zoomBy(ratio);
        // Two fingers moving together scroll the slab, one slice per 12 px.
        this.touchScroll = (this.touchScroll || 0) + middle(points) - middle(last);
        while (Math.abs(this.touchScroll) >= 12) {
          const step = Math.sign(this.touchScroll);
          this.slab(step);
          this.touchScroll -= step * 12;
        }
      }
    }
    if (phase !== 'move') this.touchScroll = 0;
    this.lastTouches = points.length ? points : null;
  }

  onKey(e) {
    if (e.target && ['INPUT', 'SELECT', 'TEXTAREA'].includes(e.target.tagName)) return;
    const v = this.current();
    if (!v) return;
    const presets = this.host.presets();
    const k = e.key;
    let handled = true;
    if (k >= '0' && k <= '9') {
      const index = k === '0' ? 9 : Number(k) - 1;
      if (presets[index]) this.change({}, presets[index].name);
    } else if (k === 'm' || k === 'M') {
      this.change({ mode: MODES[(MODES.indexOf(v.mode) + 1) % MODES.length] });
    } else if (k === '+' || k === '=') {
      this.change({ stereo: { parallax_deg: clampField('stereo.parallax_deg', v.stereo.parallax_deg + PARALLAX_STEP_DEG) } });
    } else if (k === '-' || k === '_') {
      this.change({ stereo: { parallax_deg: clampField('stereo.parallax_deg', v.stereo.parallax_deg - PARALLAX_STEP_DEG) } });
    } else if (k === 'ArrowUp') this.slab(e.shiftKey ? SLAB_FAST_STEPS : 1);
    else if (k === 'ArrowDown') this.slab(e.shiftKey ? -SLAB_FAST_STEPS : -1);
    else if (k === ']') this.thicken(1);
    else if (k === '[') this.thicken(-1);
    else if (k === 'z' || k === 'Z') this.host.reset();
    else if (k === 'a' || k === 'A') this.host.setStereo('anaglyph');
    else if (k === 'b' || k === 'B') this.host.setStereo('side-by-side');
    else if (k === 'i' || k === 'I') this.host.setStereo('row-interlaced');
    else if (k === 'l' || k === 'L') this.host.setStereo('left');
    else if (k === 'r' || k === 'R') this.host.setStereo('right');
    else if (k === 'e' || k === 'E') this.host.toggleSwap();
    else if (k === 'o' || k === 'O') this.host.toggleReadout();
    else handled = false;
    if (handled) e.preventDefault();
  }
}

function isObject(v) {
  return v !== null && typeof v === 'object' && !Array.isArray(v);
}

function mergeDeep(a, b) {
  const out = { ...a };
  for (const [k, v] of Object.entries(b)) out[k] = isObject(v) && isObject(out[k]) ? mergeDeep(out[k], v) : v;
  return out;
}
