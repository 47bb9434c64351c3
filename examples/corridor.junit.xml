<?xml version="1.0" encoding="UTF-8"?>
<testsuites name="diffeocert models/corridor.safetensors" tests="4" failures="0" errors="0" skipped="0" time="3.488426">
  <testsuite name="diffeocert models/corridor.safetensors" tests="4" failures="0" errors="0" skipped="0" time="3.488426">
    <properties>
      <property name="verdict" value="certified"/>
      <property name="explanation" value="every boundary point maps at distance &gt;= 2.45832"/>
      <property name="radius" value="2.4583233305480423"/>
      <property name="radius_mode" value="max (open ball of radius lower_bound)"/>
      <property name="model.path" value="models/corridor.safetensors"/>
      <property name="model.sha256" value="679c94f89706b57ecf6d06d9f9cf9abbec6048506964604bd472f00b1fdb6b9c"/>
      <property name="safe_set.source" value="scenario:corridor"/>
      <property name="safe_set.sha256" value="01d5cb39b263a8fab59e91a7139cb7df258a25abd167f6186f78e1ce50e01cdc"/>
      <property name="tool.version" value="0.1.0"/>
      <property name="schema" value="diffeocert.certificate/1"/>
    </properties>
    <testcase name="boundary_clearance" classname="diffeocert.models_corridor.boundary_clearance" time="2.944274">
      <system-out>status: certified
statement: min over the boundary of X_safe of |g(x) - c|, bounds exact up to proved rounding
lower_bound: 2.4583233305480423
upper_bound: 2.458323330630406
radius: 2.4583233305480423
witness: {&quot;edge&quot;:2,&quot;t&quot;:0.7211229126346662,&quot;value&quot;:2.4583233306034744,&quot;x_model&quot;:[0.2848596359206667,0.5],&quot;x_world&quot;:[-3.4422458252693326,0.0]}
property: {
 &quot;edges&quot;: 16,
 &quot;evaluations&quot;: 24619,
 &quot;gap_closed&quot;: true,
 &quot;lower_bound&quot;: 2.4583233305480423,
 &quot;max_piece_rounding_bound&quot;: 5.542517412812143e-11,
 &quot;method&quot;: &quot;exact-relu-sweep&quot;,
 &quot;pieces&quot;: 1030,
 &quot;proved&quot;: true,
 &quot;refined_piece_layers_stable&quot;: 9,
 &quot;refined_piece_layers_unstable&quot;: 3,
 &quot;refined_pieces&quot;: 2,
 &quot;relative_gap&quot;: 3.350409299583077e-11,
 &quot;relaxed_units&quot;: 1908,
 &quot;search&quot;: {
  &quot;evaluations&quot;: 24619,
  &quot;found_by&quot;: &quot;ipopt&quot;,
  &quot;seconds&quot;: 2.933739918,
  &quot;value&quot;: 2.4583233306034695,
  &quot;x_world&quot;: [
   -3.442245825269331,
   0.0
  ]
 },
 &quot;seconds&quot;: 2.944273668,
 &quot;splits&quot;: 954,
 &quot;statement&quot;: &quot;min over the boundary of X_safe of |g(x) - c|, bounds exact up to proved rounding&quot;,
 &quot;status&quot;: &quot;certified&quot;,
 &quot;upper_bound&quot;: 2.458323330630406,
 &quot;witness&quot;: {
  &quot;edge&quot;: 2,
  &quot;t&quot;: 0.7211229126346662,
  &quot;value&quot;: 2.4583233306034744,
  &quot;x_model&quot;: [
   0.2848596359206667,
   0.5
  ],
  &quot;x_world&quot;: [
   -3.4422458252693326,
   0.0
  ]
 },
 &quot;worst_case_found_by&quot;: &quot;ipopt (confirmed by exact-relu-sweep)&quot;
}
</system-out>
    </testcase>
    <testcase name="center_preimage" classname="diffeocert.models_corridor.center_preimage" time="0.000000">
      <system-out>status: certified
statement: g^{-1}(c) lies in the interior of X_safe
property: {
 &quot;detail&quot;: &quot;preimage of the centre lies in the interior of the safe set&quot;,
 &quot;enclosure_radius_world&quot;: 0.00017460397309813116,
 &quot;preimage_model&quot;: [
  0.5,
  0.875
 ],
 &quot;preimage_world&quot;: [
  0.0,
  6.0
 ],
 &quot;statement&quot;: &quot;g^{-1}(c) lies in the interior of X_safe&quot;,
 &quot;status&quot;: &quot;certified&quot;
}
</system-out>
    </testcase>
    <testcase name="coverage" classname="diffeocert.models_corridor.coverage" time="0.496631">
      <system-out>status: measured
statement: area(X&#39;) / area(X_safe), X&#39; = g^{-1}(B(c, r)) as a polygon through its boundary curve
value: 0.9815841259305937
property: {
 &quot;area_safe_set&quot;: 160.0,
 &quot;area_x_prime&quot;: 157.053460148895,
 &quot;max_chord&quot;: 0.012648940602938882,
 &quot;max_inverse_residual&quot;: 2.608434467460741e-13,
 &quot;polygon_is_simple&quot;: true,
 &quot;polygon_points&quot;: 13335,
 &quot;refinement_converged&quot;: true,
 &quot;seconds&quot;: 0.496630752,
 &quot;statement&quot;: &quot;area(X&#39;) / area(X_safe), X&#39; = g^{-1}(B(c, r)) as a polygon through its boundary curve&quot;,
 &quot;status&quot;: &quot;measured&quot;,
 &quot;value&quot;: 0.9815841259305937
}
</system-out>
    </testcase>
    <testcase name="local_bounds" classname="diffeocert.models_corridor.local_bounds" time="0.047522">
      <system-out>status: measured
statement: S3-S6 sampled on a grid of X&#39; (not a proof): local sigma(G), velocity bound, kappa, push-forward identity G f = lambda (z* - z), barrier dh/dt + 2 lambda h &gt;= 0
property: {
 &quot;kappa_local&quot;: 287945.81213309866,
 &quot;kappa_structural&quot;: 308766848.490468,
 &quot;lambda&quot;: 1.0,
 &quot;max_pushforward_residual&quot;: 1.048400993899379e-13,
 &quot;max_velocity_sampled_world&quot;: 27652.573523904935,
 &quot;min_barrier_margin&quot;: 0.30656718607383265,
 &quot;samples&quot;: 6114,
 &quot;seconds&quot;: 0.047521707,
 &quot;sigma_max&quot;: 368.1198525050532,
 &quot;sigma_max_at_world&quot;: [
  6.0,
  4.08
 ],
 &quot;sigma_min&quot;: 0.0012784344727156346,
 &quot;sigma_min_at_world&quot;: [
  -0.7199999999999998,
  4.08
 ],
 &quot;statement&quot;: &quot;S3-S6 sampled on a grid of X&#39; (not a proof): local sigma(G), velocity bound, kappa, push-forward identity G f = lambda (z* - z), barrier dh/dt + 2 lambda h &gt;= 0&quot;,
 &quot;status&quot;: &quot;measured&quot;,
 &quot;structural_mu&quot;: 5.2183131259616266e-05,
 &quot;structural_nu&quot;: 16112.420983396141,
 &quot;velocity_bound_local_world&quot;: 61533.34273788416,
 &quot;velocity_bound_paper_world&quot;: 1507505.2929684203
}
</system-out>
    </testcase>
  </testsuite>
</testsuites>
