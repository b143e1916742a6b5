// Puts a stereo pair on the screen. Each eye is first scaled to where it goes on the canvas; the
// composition then works per canvas pixel, so that row interlacing follows the canvas's rows (a
// passive polarised display's lines) whatever the zoom of the page.

export const STEREO_MODES = ['anaglyph', 'side-by-side', 'row-interlaced', 'left', 'right'];

/**
 * Where each eye's image goes on a canvas of cw x ch for a pair of w x h: one rectangle for the
 * composited modes, one per half for side-by-side. Aspect kept, centred, whole pixels.
 */
export function layout(mode, cw, ch, w, h) {
  const fit = (x0, y0, aw, ah) => {
    const s = Math.min(aw / w, ah / h);
    const dw = Math.max(1, Math.floor(w * s));
    const dh = Math.max(1, Math.floor(h * s));
    return { x: x0 + Math.floor((aw - dw) / 2), y: y0 + Math.floor((ah - dh) / 2), w: dw, h: dh };
  };
  if (mode === 'side-by-side') {
    const half = Math.floor(cw / 2);
    return { left: fit(0, 0, half, ch), right: fit(half, 0, cw - half, ch) };
  }
  const r = fit(0, 0, cw, ch);
  return { left: r, right: r };
}

/**
 * Composes into out (RGBA, cw x ch) from leftRgba and rightRgba: the eyes already scaled and placed
 * per layout() on canvases of the same size (grey in r = g = b); an eye swap is the caller's, by
 * passing the eyes the other way round. anaglyph: red = left, green and blue = right; row-interlaced: even canvas rows left, odd right.
 */
export function compose(mode, L, R, out, cw, ch) {
  const n = cw * ch * 4;
  switch (mode) {
    case 'anaglyph':
      for (let i = 0; i < n; i += 4) {
        out[i] = L[i];
        out[i + 1] = R[i + 1];
        out[i + 2] = R[i + 2];
        out[i + 3] = 255;
      }
      break;
    case 'row-interlaced':
      for (let y = 0; y < ch; y++) {
        const src = y % 2 === 0 ? L : R;
        const start = y * cw * 4;
        out.set(src.subarray(start, start + cw * 4), start);
      }
      break;
    case 'side-by-side':
      // The two halves do not overlap: the left canvas holds only the left half's picture.
      for (let i = 0; i < n; i += 4) {
        out[i] = Math.max(L[i], R[i]);
        out[i + 1] = Math.max(L[i + 1], R[i + 1]);
        out[i + 2] = Math.max(L[i + 2], R[i + 2]);
        out[i + 3] = 255;
      }
      break;
    case 'right':
      out.set(R.subarray(0, n));
      break;
    case 'left':
    default:
      out.set(L.subarray(0, n));
      break;
  }
}
