<?xml version="1.0" encoding="UTF-8"?>
<testsuites name="diffeocert models/corridor.safetensors [corridor-safety]" tests="10" failures="0" errors="0" skipped="0" time="0.279635">
  <testsuite name="diffeocert models/corridor.safetensors [corridor-safety]" tests="10" failures="0" errors="0" skipped="0" time="0.279635">
    <properties>
      <property name="verdict" value="certified"/>
      <property name="explanation" value="every boundary point maps at distance &gt;= 2.417118823135086"/>
      <property name="radius" value="2.417118823135086"/>
      <property name="radius_mode" value="max (open ball of radius lower_bound)"/>
      <property name="model.path" value="models/corridor.safetensors"/>
      <property name="model.sha256" value="ab3da95edb850e050a7954333948015544e3723ece4bce51d7e29922f23863ab"/>
      <property name="safe_set.source" value="scenario:corridor"/>
      <property name="safe_set.sha256" value="01d5cb39b263a8fab59e91a7139cb7df258a25abd167f6186f78e1ce50e01cdc"/>
      <property name="property_file.path" value="examples/corridor.property.yaml"/>
      <property name="property_file.sha256" value="9b609b896acc2b40822f35ec7358ca625d40375b9c64f13ce8a9b107b62e2108"/>
      <property name="tool.version" value="0.1.0"/>
      <property name="schema" value="diffeocert.certificate/1"/>
    </properties>
    <testcase name="barrier" classname="diffeocert.models_corridor.corridor-safety.barrier" time="0.000000">
      <system-out>status: certified
statement: h = r^2 - |g(x) - c|^2: dh/dt + 2 lambda h = 2 lambda (r^2 - &lt;g(x) - c, g(x*) - c&gt;) &gt;= 0 for the exact flow (Prop. 1); the implemented f (LU solve) has |G f - lambda (z* - z)| &lt;= max_pushforward_residual lambda |z* - z| in every linear region, so dh/dt + 2 lambda h &gt;= min_barrier_margin lambda r^2
property: {
 &quot;max_pushforward_residual&quot;: 3.3971095776056985e-13,
 &quot;method&quot;: &quot;region-enumeration&quot;,
 &quot;min_barrier_margin&quot;: -1.35884383104228e-12,
 &quot;radius&quot;: 2.417118823135086,
 &quot;statement&quot;: &quot;h = r^2 - |g(x) - c|^2: dh/dt + 2 lambda h = 2 lambda (r^2 - &lt;g(x) - c, g(x*) - c&gt;) &gt;= 0 for the exact flow (Prop. 1); the implemented f (LU solve) has |G f - lambda (z* - z)| &lt;= max_pushforward_residual lambda |z* - z| in every linear region, so dh/dt + 2 lambda h &gt;= min_barrier_margin lambda r^2&quot;,
 &quot;status&quot;: &quot;certified&quot;
}
</system-out>
    </testcase>
    <testcase name="boundary_clearance" classname="diffeocert.models_corridor.corridor-safety.boundary_clearance" time="0.003795">
      <system-out>status: certified
statement: min over the boundary of X_safe of |g(x) - c|, bounds exact up to proved rounding
lower_bound: 2.417118823135086
upper_bound: 2.4171188231587562
radius: 2.417118823135086
witness: {&quot;edge&quot;:9,&quot;t&quot;:0.0,&quot;value&quot;:2.417118823146954,&quot;x_model&quot;:[0.75,0.25],&quot;x_world&quot;:[4.0,-4.0]}
property: {
 &quot;cut_pieces&quot;: 0,
 &quot;edges&quot;: 16,
 &quot;evaluations&quot;: 81,
 &quot;gap_closed&quot;: true,
 &quot;lower_bound&quot;: 2.417118823135086,
 &quot;max_piece_rounding_bound&quot;: 1.1859335919460259e-11,
 &quot;method&quot;: &quot;exact-relu-sweep&quot;,
 &quot;pieces&quot;: 714,
 &quot;proved&quot;: true,
 &quot;refined_piece_layers_stable&quot;: 10,
 &quot;refined_piece_layers_unstable&quot;: 2,
 &quot;refined_pieces&quot;: 2,
 &quot;relative_gap&quot;: 9.792631896381413e-12,
 &quot;relaxed_units&quot;: 1276,
 &quot;search&quot;: {
  &quot;evaluations&quot;: 81,
  &quot;found_by&quot;: &quot;sampling&quot;,
  &quot;role&quot;: &quot;cross-check&quot;,
  &quot;samples&quot;: 64,
  &quot;seconds&quot;: 8.6394e-05,
  &quot;value&quot;: 2.417118823146954,
  &quot;x_world&quot;: [
   4.0,
   -4.0
  ]
 },
 &quot;seconds&quot;: 0.003795124,
 &quot;splits&quot;: 638,
 &quot;statement&quot;: &quot;min over the boundary of X_safe of |g(x) - c|, bounds exact up to proved rounding&quot;,
 &quot;status&quot;: &quot;certified&quot;,
 &quot;upper_bound&quot;: 2.417118823158756,
 &quot;witness&quot;: {
  &quot;edge&quot;: 9,
  &quot;t&quot;: 0.0,
  &quot;value&quot;: 2.417118823146954,
  &quot;x_model&quot;: [
   0.75,
   0.25
  ],
  &quot;x_world&quot;: [
   4.0,
   -4.0
  ]
 },
 &quot;worst_case_found_by&quot;: &quot;exact-relu-sweep (cross-checked by sampling)&quot;
}
</system-out>
    </testcase>
    <testcase name="center_preimage" classname="diffeocert.models_corridor.corridor-safety.center_preimage" time="0.000000">
      <system-out>status: certified
statement: g^{-1}(c) lies in the interior of X_safe
property: {
 &quot;detail&quot;: &quot;preimage of the centre lies in the interior of the safe set&quot;,
 &quot;enclosure_radius_world&quot;: 7.024277526358328e-06,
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
    <testcase name="coverage" classname="diffeocert.models_corridor.corridor-safety.coverage" time="0.038317">
      <system-out>status: certified
statement: area(X&#39;) / area(X_safe) in [proved.lower, proved.upper] (value: their middle); polygon_value: X&#39; = g^{-1}(B(c, r)) as a polygon through its boundary curve
value: 0.9435163102455212
property: {
 &quot;area_safe_set&quot;: 160.0,
 &quot;area_x_prime&quot;: 150.96260963928341,
 &quot;max_chord&quot;: 0.01264733342713878,
 &quot;max_inverse_residual&quot;: 1.598241625249557e-14,
 &quot;polygon_area_x_prime&quot;: 150.9625686639975,
 &quot;polygon_is_simple&quot;: true,
 &quot;polygon_points&quot;: 13315,
 &quot;polygon_value&quot;: 0.9435160541499844,
 &quot;proved&quot;: {
  &quot;area_x_prime_lower&quot;: 150.96260960125935,
  &quot;area_x_prime_upper&quot;: 150.96260967730748,
  &quot;lower&quot;: 0.9435163100078652,
  &quot;statement&quot;: &quot;lower &lt;= area(X&#39;) / area(X_safe) &lt;= upper, rounding included: summed over the linear regions of g (each cell&#39;s share of the ball&#39;s preimage in closed form, with its error bound), or pi r^2 for a map with det G = 1&quot;,
  &quot;upper&quot;: 0.9435163104831772
 },
 &quot;refinement_converged&quot;: true,
 &quot;seconds&quot;: 0.038316999,
 &quot;statement&quot;: &quot;area(X&#39;) / area(X_safe) in [proved.lower, proved.upper] (value: their middle); polygon_value: X&#39; = g^{-1}(B(c, r)) as a polygon through its boundary curve&quot;,
 &quot;status&quot;: &quot;certified&quot;,
 &quot;value&quot;: 0.9435163102455212
}
</system-out>
    </testcase>
    <testcase name="gate_min_coverage" classname="diffeocert.models_corridor.corridor-safety.gate_min_coverage" time="0.000000">
      <system-out>status: certified
statement: coverage area(X&#39;) / area(X_safe) &gt;= 0.94 (proved over the linear regions of g)
value: 0.9435163102455212
property: {
 &quot;detail&quot;: &quot;proved coverage &gt;= 94.35% &gt;= required 94.00%&quot;,
 &quot;limit&quot;: 0.94,
 &quot;method&quot;: &quot;gate&quot;,
 &quot;passed&quot;: true,
 &quot;proved_lower&quot;: 0.9435163100078652,
 &quot;proved_upper&quot;: 0.9435163104831772,
 &quot;statement&quot;: &quot;coverage area(X&#39;) / area(X_safe) &gt;= 0.94 (proved over the linear regions of g)&quot;,
 &quot;status&quot;: &quot;certified&quot;,
 &quot;value&quot;: 0.9435163102455212
}
</system-out>
    </testcase>
    <testcase name="gradient_flow.natural_gradient" classname="diffeocert.models_corridor.corridor-safety.gradient_flow.natural_gradient" time="0.005654">
      <system-out>status: certified
statement: S9, the planner&#39;s flow: X&#39; is forward invariant under the natural gradient flow G(x) xdot = lambda (z* - g(x)) for every goal in X&#39;
property: {
 &quot;max_outward_sampled&quot;: -0.0031497376358171625,
 &quot;max_outward_sampled_at_world&quot;: [
  4.123766066948328,
  4.044375981517753
 ],
 &quot;seconds&quot;: 0.005654073,
 &quot;statement&quot;: &quot;S9, the planner&#39;s flow: X&#39; is forward invariant under the natural gradient flow G(x) xdot = lambda (z* - g(x)) for every goal in X&#39;&quot;,
 &quot;status&quot;: &quot;certified&quot;
}
</system-out>
    </testcase>
    <testcase name="gradient_flow.gradient" classname="diffeocert.models_corridor.corridor-safety.gradient_flow.gradient" time="0.000000">
      <system-out>status: measured
statement: S9, a comparison outside the verdict (not the planner&#39;s flow): is X&#39; forward invariant under the plain gradient flow xdot = -lambda grad_x (1/2)|g(x) - g(x*)|^2?
witness: {&quot;boundary_angle&quot;:3.9239228554114702,&quot;boundary_model&quot;:[0.37000604693634354,0.011437477422956598],&quot;boundary_residual&quot;:3.1086244689504383e-15,&quot;boundary_world&quot;:[-2.0799032490185034,-7.817000361232695],&quot;goal_distance&quot;:2.392947634903736,&quot;goal_in_x_prime&quot;:true,&quot;goal_model&quot;:[0.3417219065566181,0.4907514152402727],&quot;goal_world&quot;:[-2.5324494950941103,-0.14797735615563656],&quot;outward&quot;:3.1549225589574506}
property: {
 &quot;comparison_status&quot;: &quot;violated&quot;,
 &quot;found_by&quot;: &quot;sampling&quot;,
 &quot;max_outward&quot;: 3.1549225589574257,
 &quot;statement&quot;: &quot;S9, a comparison outside the verdict (not the planner&#39;s flow): is X&#39; forward invariant under the plain gradient flow xdot = -lambda grad_x (1/2)|g(x) - g(x*)|^2?&quot;,
 &quot;status&quot;: &quot;measured&quot;,
 &quot;witness&quot;: {
  &quot;boundary_angle&quot;: 3.9239228554114702,
  &quot;boundary_model&quot;: [
   0.37000604693634354,
   0.011437477422956598
  ],
  &quot;boundary_residual&quot;: 3.1086244689504383e-15,
  &quot;boundary_world&quot;: [
   -2.0799032490185034,
   -7.817000361232695
  ],
  &quot;goal_distance&quot;: 2.392947634903736,
  &quot;goal_in_x_prime&quot;: true,
  &quot;goal_model&quot;: [
   0.3417219065566181,
   0.4907514152402727
  ],
  &quot;goal_world&quot;: [
   -2.5324494950941103,
   -0.14797735615563656
  ],
  &quot;outward&quot;: 3.1549225589574506
 }
}
</system-out>
    </testcase>
    <testcase name="lipschitz" classname="diffeocert.models_corridor.corridor-safety.lipschitz" time="0.231868">
      <system-out>status: certified
statement: over X&#39; = g^{-1}(B(c, r)): m &lt;= sigma(G(x)) &lt;= M; over conv(X_safe): sigma_max(G) &lt;= M_hull. Hence |g(x) - g(y)| &lt;= M_hull |x - y|, and |x - y| &lt;= |g(x) - g(y)| / m for x, y in X&#39; (the ball is convex)
property: {
 &quot;enumeration&quot;: {
  &quot;ambiguous_units&quot;: 82244,
  &quot;complete&quot;: true,
  &quot;fallback_regions&quot;: 0,
  &quot;flip_sets&quot;: 158624,
  &quot;flip_sets_precise&quot;: 37,
  &quot;max_jacobian_error&quot;: 3.1465766364098746e-10
 },
 &quot;method&quot;: &quot;region-enumeration&quot;,
 &quot;regions&quot;: 22091,
 &quot;regions_x_prime&quot;: 14139,
 &quot;sampled&quot;: {
  &quot;kappa&quot;: 498.5411586687213,
  &quot;points&quot;: 4096,
  &quot;points_x_prime&quot;: 2520,
  &quot;sigma_max&quot;: 124.55058134139051,
  &quot;sigma_max_hull&quot;: 162.3444472107409,
  &quot;sigma_min&quot;: 0.3256390057026729,
  &quot;statement&quot;: &quot;what sampling alone says, for comparison (attained values on a 64 x 64 grid of the hull&#39;s bounding box, not bounds): sampling misses the thin regions where the extremes sit&quot;,
  &quot;velocity&quot;: 7.931785203926145,
  &quot;velocity_world&quot;: 126.90856326281832
 },
 &quot;seconds&quot;: 0.231868404,
 &quot;sigma_max&quot;: {
  &quot;lower_bound&quot;: 124.5505813411951,
  &quot;method&quot;: &quot;region-enumeration&quot;,
  &quot;statement&quot;: &quot;M = max over X&#39; of sigma_max(G(x)); proved: upper_bound&quot;,
  &quot;status&quot;: &quot;certified&quot;,
  &quot;upper_bound&quot;: 124.55058134159981,
  &quot;witness&quot;: {
   &quot;value&quot;: 124.55058134139051,
   &quot;x_model&quot;: [
    0.7410149764638224,
    0.7578302631527081
   ],
   &quot;x_world&quot;: [
    3.8562396234211587,
    4.125284210443329
   ]
  }
 },
 &quot;sigma_max_hull&quot;: {
  &quot;lower_bound&quot;: 184.02288095238376,
  &quot;method&quot;: &quot;region-enumeration&quot;,
  &quot;statement&quot;: &quot;M_hull = max over conv(X_safe) of sigma_max(G(x)); proved: upper_bound&quot;,
  &quot;status&quot;: &quot;certified&quot;,
  &quot;upper_bound&quot;: 184.02288095300543,
  &quot;witness&quot;: {
   &quot;value&quot;: 184.02288095268293,
   &quot;x_model&quot;: [
    0.5412988756120146,
    0.00041749695032555767
   ],
   &quot;x_world&quot;: [
    0.6607820097922339,
    -7.993320048794791
   ]
  }
 },
 &quot;sigma_min&quot;: {
  &quot;lower_bound&quot;: 0.3256390056944707,
  &quot;method&quot;: &quot;region-enumeration&quot;,
  &quot;statement&quot;: &quot;m = min over X&#39; of sigma_min(G(x)); proved: lower_bound&quot;,
  &quot;status&quot;: &quot;certified&quot;,
  &quot;upper_bound&quot;: 0.32563900571041304,
  &quot;witness&quot;: {
   &quot;value&quot;: 0.3256390057026729,
   &quot;x_model&quot;: [
    0.7019769234036516,
    0.7551597783284978
   ],
   &quot;x_world&quot;: [
    3.2316307744584254,
    4.082556453255965
   ]
  }
 },
 &quot;statement&quot;: &quot;over X&#39; = g^{-1}(B(c, r)): m &lt;= sigma(G(x)) &lt;= M; over conv(X_safe): sigma_max(G) &lt;= M_hull. Hence |g(x) - g(y)| &lt;= M_hull |x - y|, and |x - y| &lt;= |g(x) - g(y)| / m for x, y in X&#39; (the ball is convex)&quot;,
 &quot;status&quot;: &quot;certified&quot;,
 &quot;structural_mu&quot;: 0.0005877919211978419,
 &quot;structural_nu&quot;: 8377.703905888002
}
</system-out>
    </testcase>
    <testcase name="stability" classname="diffeocert.models_corridor.corridor-safety.stability" time="0.000000">
      <system-out>status: certified
statement: |x(t) - x*| &lt;= kappa e^{-lambda t} |x0 - x*| for x0, x* in X&#39; (Thm 1(3)), kappa = M_hull / m
property: {
 &quot;kappa&quot;: {
  &quot;lower_bound&quot;: 565.1131397816424,
  &quot;upper_bound&quot;: 565.1131398112183
 },
 &quot;kappa_structural&quot;: 14252839.489211341,
 &quot;lambda&quot;: 1.0,
 &quot;method&quot;: &quot;region-enumeration&quot;,
 &quot;statement&quot;: &quot;|x(t) - x*| &lt;= kappa e^{-lambda t} |x0 - x*| for x0, x* in X&#39; (Thm 1(3)), kappa = M_hull / m&quot;,
 &quot;status&quot;: &quot;certified&quot;
}
</system-out>
    </testcase>
    <testcase name="velocity" classname="diffeocert.models_corridor.corridor-safety.velocity" time="0.000000">
      <system-out>status: certified
statement: sup over x, x* in X&#39; of |f(x, x*)|, f = lambda G(x)^{-1} (g(x*) - g(x)), proved per linear region as lambda (r + max |g(x) - c|) / sigma_min; paper_bound = 2 lambda r / mu_g (Thm 1(2), Cor. 1)
upper_bound: 8.401938580463196
property: {
 &quot;attained&quot;: {
  &quot;found_by&quot;: &quot;extreme-points&quot;,
  &quot;goal_world&quot;: [
   -5.358887512739905,
   -7.911395880445979
  ],
  &quot;value&quot;: 7.910993234459291,
  &quot;value_world&quot;: 126.57589175134865,
  &quot;x_world&quot;: [
   6.321545283215279,
   2.8001530199515816
  ]
 },
 &quot;finite_time&quot;: {
  &quot;lower_bound&quot;: 0.008028866579573324,
  &quot;lower_bound_world&quot;: 0.12846186527317313,
  &quot;statement&quot;: &quot;finite-time flow f = lambda G^{-1} (z* - z) / |z* - z| (S8): lambda / M &lt;= |f| &lt;= lambda / m&quot;,
  &quot;upper_bound&quot;: 3.070885190388543,
  &quot;upper_bound_world&quot;: 49.134163046216706
 },
 &quot;lambda&quot;: 1.0,
 &quot;method&quot;: &quot;region-enumeration&quot;,
 &quot;paper_bound&quot;: 8224.403010539243,
 &quot;paper_bound_world&quot;: 131590.44816862795,
 &quot;statement&quot;: &quot;sup over x, x* in X&#39; of |f(x, x*)|, f = lambda G(x)^{-1} (g(x*) - g(x)), proved per linear region as lambda (r + max |g(x) - c|) / sigma_min; paper_bound = 2 lambda r / mu_g (Thm 1(2), Cor. 1)&quot;,
 &quot;status&quot;: &quot;certified&quot;,
 &quot;upper_bound&quot;: 8.401938580463195,
 &quot;upper_bound_world&quot;: 134.43101728741118
}
</system-out>
    </testcase>
  </testsuite>
</testsuites>
