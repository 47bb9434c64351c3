<?xml version="1.0" encoding="UTF-8"?>
<testsuites name="diffeocert models/corridor.safetensors" tests="7" failures="0" errors="0" skipped="0" time="7.624554">
  <testsuite name="diffeocert models/corridor.safetensors" tests="7" failures="0" errors="0" skipped="0" time="7.624554">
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
    <testcase name="barrier" classname="diffeocert.models_corridor.barrier" time="0.000000">
      <system-out>status: certified
statement: h = r^2 - |g(x) - c|^2: dh/dt + 2 lambda h = 2 lambda (r^2 - &lt;g(x) - c, g(x*) - c&gt;) &gt;= 0 for the exact flow (Prop. 1); the implemented f (LU solve) has |G f - lambda (z* - z)| &lt;= max_pushforward_residual lambda |z* - z| in every linear region, so dh/dt + 2 lambda h &gt;= min_barrier_margin lambda r^2
property: {
 &quot;max_pushforward_residual&quot;: 8.577827232237613e-10,
 &quot;method&quot;: &quot;region-enumeration&quot;,
 &quot;min_barrier_margin&quot;: -3.431130892895047e-09,
 &quot;radius&quot;: 2.4583233305480423,
 &quot;statement&quot;: &quot;h = r^2 - |g(x) - c|^2: dh/dt + 2 lambda h = 2 lambda (r^2 - &lt;g(x) - c, g(x*) - c&gt;) &gt;= 0 for the exact flow (Prop. 1); the implemented f (LU solve) has |G f - lambda (z* - z)| &lt;= max_pushforward_residual lambda |z* - z| in every linear region, so dh/dt + 2 lambda h &gt;= min_barrier_margin lambda r^2&quot;,
 &quot;status&quot;: &quot;certified&quot;
}
</system-out>
    </testcase>
    <testcase name="boundary_clearance" classname="diffeocert.models_corridor.boundary_clearance" time="4.053987">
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
  &quot;seconds&quot;: 4.032923234,
  &quot;value&quot;: 2.4583233306034695,
  &quot;x_world&quot;: [
   -3.442245825269331,
   0.0
  ]
 },
 &quot;seconds&quot;: 4.053987407,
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
    <testcase name="coverage" classname="diffeocert.models_corridor.coverage" time="0.463576">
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
 &quot;seconds&quot;: 0.463576249,
 &quot;statement&quot;: &quot;area(X&#39;) / area(X_safe), X&#39; = g^{-1}(B(c, r)) as a polygon through its boundary curve&quot;,
 &quot;status&quot;: &quot;measured&quot;,
 &quot;value&quot;: 0.9815841259305937
}
</system-out>
    </testcase>
    <testcase name="lipschitz" classname="diffeocert.models_corridor.lipschitz" time="3.106991">
      <system-out>status: certified
statement: over X&#39; = g^{-1}(B(c, r)): m &lt;= sigma(G(x)) &lt;= M; over conv(X_safe): sigma_max(G) &lt;= M_hull. Hence |g(x) - g(y)| &lt;= M_hull |x - y|, and |x - y| &lt;= |g(x) - g(y)| / m for x, y in X&#39; (the ball is convex)
property: {
 &quot;enumeration&quot;: {
  &quot;ambiguous_units&quot;: 90968,
  &quot;complete&quot;: true,
  &quot;fallback_regions&quot;: 0,
  &quot;flip_sets&quot;: 175628,
  &quot;max_jacobian_error&quot;: 1.4505527996190703e-09
 },
 &quot;method&quot;: &quot;region-enumeration&quot;,
 &quot;regions&quot;: 24383,
 &quot;regions_x_prime&quot;: 15835,
 &quot;seconds&quot;: 3.106990632,
 &quot;sigma_max&quot;: {
  &quot;lower_bound&quot;: 1443.584554950387,
  &quot;method&quot;: &quot;region-enumeration&quot;,
  &quot;statement&quot;: &quot;M = max over X&#39; of sigma_max(G(x)); proved: upper_bound&quot;,
  &quot;status&quot;: &quot;certified&quot;,
  &quot;upper_bound&quot;: 1443.5845549533733,
  &quot;witness&quot;: {
   &quot;value&quot;: 1443.5845549518413,
   &quot;x_model&quot;: [
    0.25931667113562173,
    0.7512531897814272
   ],
   &quot;x_world&quot;: [
    -3.8509332618300522,
    4.020051036502835
   ]
  }
 },
 &quot;sigma_max_hull&quot;: {
  &quot;lower_bound&quot;: 1443.584554950387,
  &quot;method&quot;: &quot;region-enumeration&quot;,
  &quot;statement&quot;: &quot;M_hull = max over conv(X_safe) of sigma_max(G(x)); proved: upper_bound&quot;,
  &quot;status&quot;: &quot;certified&quot;,
  &quot;upper_bound&quot;: 1443.5845549534417,
  &quot;witness&quot;: {
   &quot;value&quot;: 1443.5845549518413,
   &quot;x_model&quot;: [
    0.25687597006983853,
    0.7511532058697212
   ],
   &quot;x_world&quot;: [
    -3.8899844788825835,
    4.01845129391554
   ]
  }
 },
 &quot;sigma_min&quot;: {
  &quot;lower_bound&quot;: 0.0012729636280610903,
  &quot;method&quot;: &quot;region-enumeration&quot;,
  &quot;statement&quot;: &quot;m = min over X&#39; of sigma_min(G(x)); proved: lower_bound&quot;,
  &quot;status&quot;: &quot;certified&quot;,
  &quot;upper_bound&quot;: 0.0012729636287289348,
  &quot;witness&quot;: {
   &quot;value&quot;: 0.0012729636284060347,
   &quot;x_model&quot;: [
    0.4769149873236874,
    0.7537444719245272
   ],
   &quot;x_world&quot;: [
    -0.36936020282100124,
    4.059911550792435
   ]
  }
 },
 &quot;statement&quot;: &quot;over X&#39; = g^{-1}(B(c, r)): m &lt;= sigma(G(x)) &lt;= M; over conv(X_safe): sigma_max(G) &lt;= M_hull. Hence |g(x) - g(y)| &lt;= M_hull |x - y|, and |x - y| &lt;= |g(x) - g(y)| / m for x, y in X&#39; (the ball is convex)&quot;,
 &quot;status&quot;: &quot;certified&quot;,
 &quot;structural_mu&quot;: 5.2183131259616266e-05,
 &quot;structural_nu&quot;: 16112.420983396141
}
</system-out>
    </testcase>
    <testcase name="stability" classname="diffeocert.models_corridor.stability" time="0.000000">
      <system-out>status: certified
statement: |x(t) - x*| &lt;= kappa e^{-lambda t} |x0 - x*| for x0, x* in X&#39; (Thm 1(3)), kappa = M_hull / m
property: {
 &quot;kappa&quot;: {
  &quot;lower_bound&quot;: 1134034.4078737097,
  &quot;upper_bound&quot;: 1134034.4084710674
 },
 &quot;kappa_structural&quot;: 308766848.490468,
 &quot;lambda&quot;: 1.0,
 &quot;method&quot;: &quot;region-enumeration&quot;,
 &quot;statement&quot;: &quot;|x(t) - x*| &lt;= kappa e^{-lambda t} |x0 - x*| for x0, x* in X&#39; (Thm 1(3)), kappa = M_hull / m&quot;,
 &quot;status&quot;: &quot;certified&quot;
}
</system-out>
    </testcase>
    <testcase name="velocity" classname="diffeocert.models_corridor.velocity" time="0.000000">
      <system-out>status: certified
statement: sup over x, x* in X&#39; of |f(x, x*)|, f = lambda G(x)^{-1} (g(x*) - g(x)), proved per linear region as lambda (r + max |g(x) - c|) / sigma_min; paper_bound = 2 lambda r / mu_g (Thm 1(2), Cor. 1)
upper_bound: 1971.3199405038974
property: {
 &quot;attained&quot;: {
  &quot;found_by&quot;: &quot;ipopt&quot;,
  &quot;goal_world&quot;: [
   -3.2910158212847858,
   -7.968668008939002
  ],
  &quot;value&quot;: 1968.785824973603,
  &quot;value_world&quot;: 31500.573199577648,
  &quot;x_world&quot;: [
   -0.4391026754584022,
   4.050900901283443
  ]
 },
 &quot;finite_time&quot;: {
  &quot;lower_bound&quot;: 0.0006927200741852623,
  &quot;lower_bound_world&quot;: 0.011083521186964191,
  &quot;statement&quot;: &quot;finite-time flow f = lambda G^{-1} (z* - z) / |z* - z| (S8): lambda / M &lt;= |f| &lt;= lambda / m&quot;,
  &quot;upper_bound&quot;: 785.5683995646809,
  &quot;upper_bound_world&quot;: 12569.0943930349
 },
 &quot;lambda&quot;: 1.0,
 &quot;method&quot;: &quot;region-enumeration&quot;,
 &quot;paper_bound&quot;: 94219.08081052636,
 &quot;paper_bound_world&quot;: 1507505.2929684224,
 &quot;statement&quot;: &quot;sup over x, x* in X&#39; of |f(x, x*)|, f = lambda G(x)^{-1} (g(x*) - g(x)), proved per linear region as lambda (r + max |g(x) - c|) / sigma_min; paper_bound = 2 lambda r / mu_g (Thm 1(2), Cor. 1)&quot;,
 &quot;status&quot;: &quot;certified&quot;,
 &quot;upper_bound&quot;: 1971.3199405038974,
 &quot;upper_bound_world&quot;: 31541.119048062374
}
</system-out>
    </testcase>
  </testsuite>
</testsuites>
