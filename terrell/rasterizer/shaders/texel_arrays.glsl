// Arrays held in 2-D textures (rasterizer/texel_arrays.py): element i of an array w texels
// wide (a power of two) is texel (i mod w, i div w). FETCH reads element i of a sampler's
// array, STORE writes element i through an image (compute stages).
ivec2 texel_of(int width, uint i) {
    return ivec2(int(i) & (width - 1), int(i) >> findMSB(width));
}
#define FETCH(array, i) texelFetch(array, texel_of(textureSize(array, 0).x, uint(i)), 0)
#define STORE(image, i, value) imageStore(image, texel_of(imageSize(image).x, uint(i)), value)
