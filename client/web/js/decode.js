// Decodes one eye's payload (messages.json "encodings") to 8-bit grey, width x height, rows from the
// top. 16-bit eyes are shown at 8 bits (the top byte): a screen shows 8.

import { decompress } from '../vendor/fzstd.mjs';

// jpeg_ls: CharLS built to WebAssembly (npm @cornerstonejs/codec-charls 1.2.7, MIT, vendored as
// vendor/charlswasm_decode.{js,wasm}: its decoder only). An Emscripten script, not a module: it is
// loaded once, as a classic script that defines CharLSWASM, the first time it is wanted.
let charls = null;
function loadCharls() {
  charls ??= new Promise((resolve, reject) => {
    const vendor = new URL('../vendor/', import.meta.url);
    const script = document.createElement('script');
    script.src = new URL('charlswasm_decode.js', vendor).href;
    script.onload = () => globalThis.CharLSWASM({ locateFile: (file) => new URL(file, vendor).href }).then(resolve, reject);
    script.onerror = () => reject(new Error('vendor/charlswasm_decode.js did not load'));
    document.head.append(script);
  });
  return charls;
}

/**
 * Resolves to true when this page can decode jpeg_ls (the decoder loaded), else false; false too
 * after timeoutMs, so that a proxy that stalls on the .wasm never keeps the page from connecting.
 */
export async function canDecodeJpegLs(timeoutMs = 3000) {
  let timer;
  const late = new Promise((_, reject) => {
    timer = setTimeout(() => reject(new Error('the jpeg_ls decoder took too long to load')), timeoutMs);
  });
  try {
    await Promise.race([loadCharls(), late]);
    return true;
  } catch {
    charls = null;
    return false;
  } finally {
    clearTimeout(timer);
  }
}

async function jpegLsToGrey(payload, width, height, bits) {
  // As the C++ decoder (payload/JpegLsCodec.cpp): a stream cut inside its scan costs CharLS seconds to
  // refuse, one that ends in its EOI marker (FF D9) does not; every whole stream does.
  const n = payload.length;
  if (n < 4 || payload[n - 2] !== 0xff || payload[n - 1] !== 0xd9) throw new Error('jpeg_ls eye does not end with its EOI marker (cut short?)');
  const codec = await loadCharls();
  const decoder = new codec.JpegLSDecoder();
  try {
    decoder.getEncodedBuffer(payload.length).set(payload);
    decoder.decode();
    const f = decoder.getFrameInfo();
    if (f.width !== width || f.height !== height || f.bitsPerSample !== bits || f.componentCount !== 1) {
      throw new Error(`jpeg_ls eye is ${f.width}x${f.height}x${f.componentCount} of ${f.bitsPerSample} bits, the header says ${width}x${height} of ${bits}`);
    }
    // Copied out: the decoder's memory goes with it. 16-bit samples come little-endian, as raw's.
    return rawToGrey(decoder.getDecodedBuffer().slice(), width, height, bits);
  } finally {
    decoder.delete();
  }
}

function rawToGrey(raw, width, height, bits) {
  const n = width * height;
  const expected = n * (bits / 8);
  if (raw.length !== expected) throw new Error(`decoded eye has ${raw.length} bytes, ${width}x${height}x${bits} needs ${expected}`);
  if (bits === 8) return new Uint8ClampedArray(raw.buffer, raw.byteOffset, n);
  const grey = new Uint8ClampedArray(n);
  for (let i = 0; i < n; i++) grey[i] = raw[2 * i + 1];
  return grey;
}

// Undoes the row-delta filter: each value was stored minus its left neighbour, modulo 2^bits.
function undoRowDelta(raw, width, height, bits) {
  if (bits === 8) {
    for (let y = 0; y < height; y++) {
      let previous = 0;
      for (let x = 0, i = y * width; x < width; x++, i++) {
        previous = (previous + raw[i]) & 0xff;
        raw[i] = previous;
      }
    }
  } else {
    for (let y = 0; y < height; y++) {
      let previous = 0;
      for (let x = 0, i = 2 * y * width; x < width; x++, i += 2) {
        previous = (previous + (raw[i] | (raw[i + 1] << 8))) & 0xffff;
        raw[i] = previous & 0xff;
        raw[i + 1] = previous >> 8;
      }
    }
  }
  return raw;
}

async function imageFileToGrey(payload, type, width, height) {
  const bitmap = await createImageBitmap(new Blob([payload], { type }));
  if (bitmap.width !== width || bitmap.height !== height) {
    throw new Error(`${type} eye is ${bitmap.width}x${bitmap.height}, the header says ${width}x${height}`);
  }
  const canvas = new OffscreenCanvas(width, height);
  const context = canvas.getContext('2d', { willReadFrequently: true });
  context.drawImage(bitmap, 0, 0);
  bitmap.close();
  const rgba = context.getImageData(0, 0, width, height).data;
  const grey = new Uint8ClampedArray(width * height);
  for (let i = 0; i < grey.length; i++) grey[i] = rgba[4 * i];
  return grey;
}

/** Resolves to a Uint8ClampedArray of width*height grey values. */
export async function decodeEye(payload, encoding, width, height, bits) {
  switch (encoding) {
    case 'raw':
      return rawToGrey(payload, width, height, bits);
    case 'zstd':
      return rawToGrey(decompress(payload), width, height, bits);
    case 'zstd_delta':
      return rawToGrey(undoRowDelta(decompress(payload), width, height, bits), width, height, bits);
    case 'png':
      return imageFileToGrey(payload, 'image/png', width, height);
    case 'jpeg':
      return imageFileToGrey(payload, 'image/jpeg', width, height);
    case 'jpeg_ls':
      return jpegLsToGrey(payload, width, height, bits);
    default:
      throw new Error(`encoding ${encoding} is not one this client decodes`);
  }
}
