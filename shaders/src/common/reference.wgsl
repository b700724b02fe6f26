// Sums of taps under REFERENCE: each tap adds w * (x - r) for a reference
// value r read among the output's own taps (its middle one), and the
// output is r plus the sum. That is exact on a flat region (every
// difference is 0), keeps the partial sums at the scale of the data's
// local variation, and needs every row's weights to sum to 1, so the host
// turns it off (r = 0: a plain sum) for zero edges and windows that cut a
// row. A reference outside the taps would make an outlier there cost
// accuracy to outputs that never read it.
// A non-finite r reads as 0: the channel that saw it is a non-finite
// tap's anyway, whatever the policy makes of it.
fn reference(v: vec4<f32>) -> vec4<f32> {
    if (!REFERENCE) {
        return vec4<f32>(0.0);
    }
    return select(v, vec4<f32>(0.0), nonfinite(v));
}
