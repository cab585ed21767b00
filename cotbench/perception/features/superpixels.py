"""SLIC superpixels of a colour image (Achanta et al. 2012), compiled: scikit-image's
``skimage.segmentation.slic`` for a 2-D image of three channels and no mask, label for
label.

It runs scikit-image 0.26's algorithm in its arithmetic for a float64 image: the image
rescaled to [0, 1] and by ``1 / compactness``, a regular grid of centres
(``skimage.util.regular_grid``), k-means windows of +/- two grid steps, every distance and
centre in float64 in the same order of operations (the grid step as a C float, as
scikit-image passes it), ties to the lower label, then the connectivity pass (a segment
under half the mean size joins its last-seen neighbour).
What differs is the order of the work, never its arithmetic: the channels as planes, the
segments offered to the pixels block by block and only where the spatial term alone can
still beat a pixel's best (``_assign``), each row's loop vectorised (no fast-math: every
pixel's arithmetic is the scalar one). ``tests/cotbench/test_features.py`` checks the
labels against scikit-image's on rendered frames and edge cases.
"""

from __future__ import annotations

import numba
import numpy as np
from skimage.util import regular_grid

MAX_ITERATIONS = 10  # k-means passes (scikit-image's max_num_iter)
MIN_SIZE_FACTOR, MAX_SIZE_FACTOR = 0.5, 3.0  # the connectivity pass's bounds, in mean segment sizes
_PIECE = 16  # columns of the row pieces whose bounds let a segment skip them
_BLOCK = (32, 64)  # rows, columns of the blocks visited one after the other (in cache)


def slic(image: np.ndarray, n_segments: int, compactness: float) -> np.ndarray:
    """Labels (H, W, intp, from 0) of ``image`` (H, W, 3, taken as float64), as
    ``skimage.segmentation.slic(image, n_segments, compactness, convert2lab=False,
    start_label=0, channel_axis=-1)`` gives them for that float64 image."""
    image = np.ascontiguousarray(image, dtype=np.float64)
    if image.ndim != 3 or image.shape[2] != 3:
        raise ValueError(f"slic: expected an (H, W, 3) image, got shape {image.shape}")
    low, high = image.min(), image.max()
    if not (np.isfinite(low) and np.isfinite(high)):
        raise ValueError("slic: the image has non-finite values")
    height, width = image.shape[:2]
    grid = regular_grid((1, height, width), n_segments)
    rows, cols = np.arange(height)[grid[1]], np.arange(width)[grid[2]]
    count = rows.size * cols.size
    centres = np.zeros((count, 5))  # y, x, then the three channels; row-major over the grid
    centres[:, 0], centres[:, 1] = np.repeat(rows, cols.size), np.tile(cols, rows.size)
    step = np.float32(max(float(s.step) if s.step is not None else 1.0 for s in grid))  # a C float there
    weight = 1.0 / float(step * step)  # 1 / S^2
    planes = _scaled_planes(image, low, high - low if high != low else 1.0, 1.0 / compactness)
    steps = regular_grid((1, height, width), count)
    step_y, step_x = (int(s.step if s.step is not None else 1) for s in steps[1:])
    labels = _assign(planes, centres, step_y, step_x, weight, MAX_ITERATIONS)
    size = height * width / count
    return _connect(labels, int(MIN_SIZE_FACTOR * size), int(MAX_SIZE_FACTOR * size))


@numba.njit(cache=True)
def _scaled_planes(image, low, span, scale):
    """The channels as planes (3, H, W): ``((image - low) / span) * scale``, each value
    in that order, as scikit-image rescales the image to [0, 1] and then by ``scale``
    (a span of 1 where the image is constant: no division there)."""
    height, width, channels = image.shape
    planes = np.empty((channels, height, width))
    divide = span != 1.0
    for y in range(height):
        for x in range(width):
            for c in range(channels):
                value = image[y, x, c] - low
                if divide:
                    value = value / span
                planes[c, y, x] = value * scale
    return planes


@numba.njit(cache=True, error_model="numpy")
def _assign(planes, centres, step_y, step_x, weight, iterations):
    """k-means over windows of +/- 2 grid steps; ``centres`` (k, 5: y, x, channels) are updated.

    Each pass gives every pixel the segment of least distance among those whose window
    holds it, the lowest label on a tie: what scikit-image's loop over the segments in
    order gives (a pixel there takes a segment strictly nearer than its best so far).
    Every segment is first offered to its own grid cell; the largest of those distances
    in each _PIECE columns of a row bounds every pixel's least distance there. Then block
    by block (its pixels stay in cache) each segment whose window meets the block is
    offered, in each row only to the span of pieces where the spatial term alone is
    within the bound: no pixel outside could take it (the colour term is >= 0 and
    rounding is monotonic)."""
    _, height, width = planes.shape
    labels = np.zeros((height, width), dtype=np.int32)
    distance = np.empty((height, width))
    pieces = (width + _PIECE - 1) // _PIECE
    bound = np.empty((height, pieces))
    nearest = np.empty(pieces)  # a segment's least squared column offset in each piece
    count = centres.shape[0]
    window = np.zeros((count, 4), dtype=np.int64)  # y_low, y_high, x_low, x_high
    dy2, dx2 = np.empty(height), np.empty(width)
    for _ in range(iterations):
        for k in range(count):
            cy, cx = centres[k, 0], centres[k, 1]
            if cy != cy or cx != cx:  # an empty segment's centre (0 / 0): no pixel is nearer to it
                window[k] = 0
                continue
            window[k, 0] = int(max(cy - float(2 * step_y), 0.0))
            window[k, 1] = int(min(cy + float(2 * step_y) + 1.0, float(height)))
            window[k, 2] = int(max(cx - float(2 * step_x), 0.0))
            window[k, 3] = int(min(cx + float(2 * step_x) + 1.0, float(width)))
        distance[:, :] = np.inf
        change = False
        for k in range(count):  # each segment over its own grid cell
            if window[k, 1] > window[k, 0]:
                y, x = int(centres[k, 0]), int(centres[k, 1])
                y0, y1 = max(window[k, 0], y - step_y // 2), min(window[k, 1], y + step_y // 2 + 1)
                x0, x1 = max(window[k, 2], x - step_x // 2), min(window[k, 3], x + step_x // 2 + 1)
                _offsets(centres[k, 0], centres[k, 1], dy2, dx2, y0, y1, x0, x1)
                for y in range(y0, y1):
                    change |= _offer_row(planes, centres, k, weight, labels, distance, dy2, dx2, y, x0, x1)
        for y in range(height):
            for piece in range(pieces):
                bound[y, piece] = distance[y, piece * _PIECE:(piece + 1) * _PIECE].max()
        for block_y in range(0, height, _BLOCK[0]):
            for block_x in range(0, width, _BLOCK[1]):
                for k in range(count):
                    y0, y1 = max(window[k, 0], block_y), min(window[k, 1], block_y + _BLOCK[0])
                    x0, x1 = max(window[k, 2], block_x), min(window[k, 3], block_x + _BLOCK[1])
                    if y0 >= y1 or x0 >= x1:
                        continue
                    _offsets(centres[k, 0], centres[k, 1], dy2, dx2, y0, y1, x0, x1)
                    first_piece, last_piece = x0 // _PIECE, (x1 - 1) // _PIECE
                    for piece in range(first_piece, last_piece + 1):
                        nearest[piece] = dx2[max(x0, piece * _PIECE):min(x1, (piece + 1) * _PIECE)].min()
                    for y in range(y0, y1):
                        first, last = first_piece, last_piece
                        while first <= last and (dy2[y] + nearest[first]) * weight > bound[y, first]:
                            first += 1
                        while last >= first and (dy2[y] + nearest[last]) * weight > bound[y, last]:
                            last -= 1
                        if first <= last:
                            _offer_row(planes, centres, k, weight, labels, distance, dy2, dx2, y,
                                       max(x0, first * _PIECE), min(x1, (last + 1) * _PIECE))
        if not change:
            break
        sums, counts = _segment_sums(planes, labels, count)
        for k in range(count):
            n = float(counts[k])
            for c in range(5):
                centres[k, c] = sums[k, c] / n
    return labels


@numba.njit(cache=True)
def _segment_sums(planes, labels, count):
    """Each segment's sums of y, x and the channels over its pixels, and its pixel count.

    The pixels are added in raster order, as scikit-image adds them; a run of one label
    along a row is added into locals (the same additions in the same order, without a
    store and reload between neighbours)."""
    _, height, width = planes.shape
    sums = np.zeros((count, 5))
    counts = np.zeros(count, dtype=np.int64)
    for y in range(height):
        p0, p1, p2, row = planes[0, y], planes[1, y], planes[2, y], labels[y]
        x = 0
        while x < width:
            k, start = row[x], x
            s_y, s_x, s_0, s_1, s_2 = sums[k, 0], sums[k, 1], sums[k, 2], sums[k, 3], sums[k, 4]
            while x < width and row[x] == k:
                s_y += float(y)
                s_x += float(x)
                s_0 += p0[x]
                s_1 += p1[x]
                s_2 += p2[x]
                x += 1
            sums[k, 0], sums[k, 1], sums[k, 2], sums[k, 3], sums[k, 4] = s_y, s_x, s_0, s_1, s_2
            counts[k] += x - start
    return sums, counts


@numba.njit(cache=True)
def _offsets(cy, cx, dy2, dx2, y_low, y_high, x_low, x_high):
    """The squared offsets of rows y_low..y_high-1 and columns x_low..x_high-1 from (cy, cx)."""
    for y in range(y_low, y_high):
        d = cy - float(y)
        dy2[y] = 0.0 + d * d  # scikit-image's (dz + dy + dx), dz = 0 in 2-D
    for x in range(x_low, x_high):
        d = cx - float(x)
        dx2[x] = d * d


@numba.njit(cache=True)
def _offer_row(planes, centres, k, weight, labels, distance, dy2, dx2, y, x_low, x_high):
    """Segment ``k`` to the pixels of row ``y``, columns x_low..x_high-1: each takes it
    where nearer than its best so far, or as near with a lower label; True where one did."""
    c0, c1, c2 = centres[k, 2], centres[k, 3], centres[k, 4]
    p0, p1, p2 = planes[0, y], planes[1, y], planes[2, y]
    row_distance, row_labels, spatial = distance[y], labels[y], dy2[y]
    label, taken = np.int32(k), 0
    for x in range(np.uint64(x_low), np.uint64(x_high)):  # unsigned: no wrap-around test, so it vectorises
        t0, t1, t2 = p0[x] - c0, p1[x] - c1, p2[x] - c2
        d = (spatial + dx2[x]) * weight + (((0.0 + t0 * t0) + t1 * t1) + t2 * t2)
        best, held = row_distance[x], row_labels[x]
        closer = (d < best) | ((d == best) & (label < held))
        row_distance[x] = min(best, d)  # d >= +0: the same value as the test's choice
        row_labels[x] = label if closer else held
        taken += closer
    return taken > 0


@numba.njit(cache=True)
def _connect(labels, min_size, max_size):
    """Relabel 4-connected components in raster order; one under ``min_size`` pixels joins
    the last labelled neighbour its breadth-first search met (scikit-image's rule)."""
    height, width = labels.shape
    out = np.full((height, width), -1, dtype=np.intp)
    queue = np.empty((max(max_size, 1), 2), dtype=np.intp)
    step_y = (0, 0, 1, -1)
    step_x = (1, -1, 0, 0)
    new = 0
    for y in range(height):
        for x in range(width):
            if out[y, x] >= 0:
                continue
            adjacent = new
            label = labels[y, x]
            out[y, x] = new
            size, visited = 1, 0
            queue[0, 0], queue[0, 1] = y, x
            while visited < size < max_size:
                for i in range(4):
                    yy, xx = queue[visited, 0] + step_y[i], queue[visited, 1] + step_x[i]
                    if 0 <= xx < width and 0 <= yy < height:
                        if labels[yy, xx] == label and out[yy, xx] == -1:
                            out[yy, xx] = new
                            queue[size, 0], queue[size, 1] = yy, xx
                            size += 1
                            if size >= max_size:
                                break
                        elif out[yy, xx] >= 0 and out[yy, xx] != new:
                            adjacent = out[yy, xx]
                visited += 1
            if size < min_size:
                for i in range(size):
                    out[queue[i, 0], queue[i, 1]] = adjacent
            else:
                new += 1
    return out
