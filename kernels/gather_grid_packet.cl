/* Beyond the paper: hitpoint packets on the grids that follow R (the photon-map analogue of ray
 * packets). One work-item gathers LANES consecutive slots of one layout group (one object) in the
 * lanes of float vectors (the template gather_grid_packet_lanes.cl, built for the 4, 8 and 16
 * lanes of PACKET_LANE_WIDTHS, clustering/src/gather_method.rs: gather_grid_packet4, 8, 16). It
 * walks once the rows of cells that the union of its lanes' h ± R boxes overlaps, and tests each
 * photon of those rows against all its lanes at a time, its side word decoded once for them
 * (photon_counts_lanes: the rule of photon_counts, lane by lane). That union is the cell range of
 * the corners of the box of the lanes' spheres: a point's cell is monotonic in each coordinate,
 * so two cell lookups give it (one pair per lane cost more than the photon loop). grid-packet's
 * grids run their rows along each object's longest side, cut finer along it
 * (clustering/src/adaptive_grid.rs shape_rows_for), so a row holds fewer photons outside the
 * packet's box for the same two range reads. A packet whose real lanes share one normal (equal
 * by value: a packet on one flat face) tests the distance only of the photons that pass the side
 * test, made once per photon for all lanes: read from packet_side_bits when that normal is its
 * object's N or -N (nearly every packet of a scene of planar objects), else by lit_side in scalar
 * code — grid-thread's test on the operands photon_counts_lanes gives every lane (the gather
 * program's unsafe-math build may round the forms differently at the rule's boundary, inside the
 * band the exactness test allows every rung). Each lane adds its photons in row order and a row's
 * in index order, as grid-thread would on these grids. A lane's tests are the photons the packet
 * visits: fewer lanes, smaller boxes, fewer tests per hitpoint, but a walk for fewer hitpoints.
 * With the packet box (`--packet-box`) a lane tests only the photons inside its packet's box, and
 * a work-item walks two consecutive packets of one object together: the rows of their union are
 * read once and each photon is compared with both boxes (the walk, not the tests, is where the
 * box's time goes). */

/* The side test of every sorted photon j against its object's normal N (the normal of the
 * object's first triangle) and against -N: bit 0 lit_side(N, side), bit 1 lit_side(-N, side).
 * A packet whose one normal equals N or -N reads its bit instead of testing: each photon
 * is tested once per gather instead of once per packet that visits it. */
__kernel void packet_side_bits(__global const float4 *ppos, __global const float4 *ppow, uint n,
                               __global const float4 *object_normals, __global uint *bits) {
    uint j = get_global_id(0);
    if (j >= n) return;
    uint side = as_uint(ppos[j].w);
    float3 nn = object_normals[as_uint(ppow[j].w)].xyz;
    bits[j] = (uint)lit_side(nn, side) | ((uint)lit_side(-nn, side) << 1);
}
