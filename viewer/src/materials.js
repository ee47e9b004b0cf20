// three.js materials of the parts, with the cut: fragments whose parameters
// exceed the item's cut values are discarded (a `bsolidParam` attribute,
// a shared `bsolidCut` uniform).
import {
  Color, DoubleSide, LineBasicMaterial, MeshBasicMaterial, MeshPhongMaterial, PointsMaterial, SRGBColorSpace, Vector3,
} from 'three';
import { LineMaterial } from 'three/examples/jsm/lines/LineMaterial.js';
import { NO_CUT } from './segments.js';

/** A cut uniform: one per item (and one per cap, whose own direction never cuts it). */
export const cutUniform = () => ({ value: new Vector3(NO_CUT, NO_CUT, NO_CUT) });

const FRAGMENT_CUT = 'if ( any( greaterThan( vBsolidParam, bsolidCut ) ) ) discard;';
// centroid: with multisampling a pixel at a triangle's edge is shaded at a
// point inside the triangle, not at its centre, where the parameters'
// (perspective) extrapolation can land anywhere, e.g. inside the cut.

/**
 * Adds the cut to a material. `paramOf` is the vertex shader's expression of
 * the vertex's parameters (an attribute declared in `declare`).
 */
function addCut(material, uniform, { declare, paramOf, after }) {
  material.onBeforeCompile = (shader) => {
    shader.uniforms.bsolidCut = uniform;
    shader.vertexShader = shader.vertexShader
      .replace('#include <common>', `#include <common>\n${declare}\ncentroid varying vec3 vBsolidParam;`)
      .replace(after, `${after}\n\tvBsolidParam = ${paramOf};`);
    shader.fragmentShader = shader.fragmentShader
      .replace('#include <common>', '#include <common>\nuniform vec3 bsolidCut;\ncentroid varying vec3 vBsolidParam;')
      .replace('void main() {', `void main() {\n\t${FRAGMENT_CUT}`);
  };
  material.customProgramCacheKey = () => 'bsolid-cut';
  return material;
}

export const srgb = (rgb) => new Color().setRGB(rgb[0], rgb[1], rgb[2], SRGBColorSpace);

/** The material of a mesh part. */
export function meshMaterial({ color, opacity, vertexColors, flat, lighting, cut }) {
  const Material = lighting ? MeshPhongMaterial : MeshBasicMaterial;
  const options = {
    color: vertexColors ? 0xffffff : srgb(color),
    vertexColors,
    side: DoubleSide,
    polygonOffset: true, // lines drawn on the surface stay in front
    polygonOffsetFactor: 1,
    polygonOffsetUnits: 1,
  };
  // Mostly diffuse, as the still pictures (plot.Scene: two-sided Lambert), with a faint highlight.
  if (lighting) Object.assign(options, { specular: 0x181818, shininess: 40, flatShading: flat });
  const material = new Material(options);
  setOpacity(material, opacity);
  if (cut) addCut(material, cut, { declare: 'attribute vec3 bsolidParam;', paramOf: 'bsolidParam', after: '#include <begin_vertex>' });
  return material;
}

/** The material of a lines part (pixel widths). */
export function lineMaterial({ color, width, opacity, vertexColors, resolution, cut }) {
  const material = new LineMaterial({
    color: vertexColors ? 0xffffff : srgb(color),
    linewidth: width,
    vertexColors,
    worldUnits: false,
  });
  material.resolution = resolution; // shared, kept at the canvas's CSS size
  setOpacity(material, opacity);
  if (cut) {
    addCut(material, cut, {
      declare: 'attribute vec3 instanceParamStart;\nattribute vec3 instanceParamEnd;',
      paramOf: '( position.y < 0.5 ) ? instanceParamStart : instanceParamEnd',
      after: 'void main() {',
    });
  }
  return material;
}

/** A thin-line material (the bounding box). */
export const boxMaterial = () => new LineBasicMaterial({ color: srgb([0.55, 0.55, 0.55]) });

/** The axes' lines (the stills' dark grey). */
export const axesMaterial = () => new LineBasicMaterial({ color: srgb([0.2, 0.2, 0.2]) });

/** The material of a points part: round dots of `size` CSS pixels (anti-aliased by alpha to coverage). */
export function pointsMaterial({ color, size, pixelRatio, opacity }) {
  const material = new PointsMaterial({ color: srgb(color), size: size * pixelRatio, sizeAttenuation: false, alphaToCoverage: true });
  material.onBeforeCompile = (shader) => {
    shader.fragmentShader = shader.fragmentShader.replace('#include <color_fragment>', `#include <color_fragment>
	float bsolidR = length( 2.0 * gl_PointCoord - 1.0 );
	float bsolidW = max( fwidth( bsolidR ), 1e-3 );
	diffuseColor.a *= 1.0 - smoothstep( 1.0 - bsolidW, 1.0 + bsolidW, bsolidR );
	if ( diffuseColor.a <= 0.0 ) discard;`);
  };
  material.customProgramCacheKey = () => 'bsolid-dot';
  setOpacity(material, opacity);
  return material;
}

/** Opacity of a material: transparent below 1, then without depth writes. */
export function setOpacity(material, opacity) {
  const transparent = opacity < 1;
  material.opacity = opacity;
  if (material.transparent !== transparent) {
    material.transparent = transparent;
    material.depthWrite = !transparent;
    material.needsUpdate = true;
  }
}
