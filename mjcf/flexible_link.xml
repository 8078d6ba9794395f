<mujoco model="flexible_link">
  <compiler angle="radian"/>
  <option timestep="0.00050000000000000001" integrator="implicitfast"/>
  <default>
    <default class="/">
      <geom contype="0" conaffinity="0"/>
      <site size="0.0040000000000000001" rgba="0.10000000000000001 0.59999999999999998 0.90000000000000002 1"/>
    </default>
  </default>
  <worldbody>
    <body name="hub">
      <joint name="hub" class="/" type="hinge" pos="0 0 0" axis="0 0 1"/>
      <inertial pos="0 0 0" mass="1" diaginertia="0.01 0.01 0.01"/>
      <geom name="hub" class="/" type="cylinder" size="0.029999999999999999 0.02" mass="0" rgba="0.20000000000000001 0.25 0.34999999999999998 1"/>
      <body name="seg1" pos="0 0 0">
        <joint name="hinge1" class="/" type="hinge" pos="0 0 0" axis="0 0 1" stiffness="1.1230037675186766" springref="0"/>
        <inertial pos="0.026249999999999999 0 0" mass="0.0051238404000000003" diaginertia="4.3784307638703878e-07 1.61466318644568e-06 1.1769440736913585e-06"/>
        <geom name="seg1" class="/" type="box" size="0.026249999999999999 0.0001905 0.01601" mass="0" pos="0.026249999999999999 0 0" rgba="0.62 0.64000000000000001 0.68000000000000005 1"/>
        <site name="node0" class="/" pos="0 0 0"/>
        <body name="seg2" pos="0.052499999999999998 0 0">
          <joint name="hinge2" class="/" type="hinge" pos="0 0 0" axis="0 0 1" stiffness="0.51795183856396887" springref="0"/>
          <inertial pos="0.026250000000000006 0 0" mass="0.0051238404000000003" diaginertia="4.3784307638703878e-07 1.61466318644568e-06 1.1769440736913585e-06"/>
          <geom name="seg2" class="/" type="box" size="0.026249999999999999 0.0001905 0.01601" mass="0" pos="0.026249999999999999 0 0" rgba="0.62 0.64000000000000001 0.68000000000000005 1"/>
          <site name="node1" class="/" pos="0 0 0"/>
          <body name="seg3" pos="0.052499999999999998 0 0">
            <joint name="hinge3" class="/" type="hinge" pos="0 0 0" axis="0 0 1" stiffness="0.53548543801295834" springref="0"/>
            <inertial pos="0.026250000000000009 0 0" mass="0.0051238404000000012" diaginertia="4.3784307638703884e-07 1.6146631864456806e-06 1.1769440736913591e-06"/>
            <geom name="seg3" class="/" type="box" size="0.026250000000000002 0.0001905 0.01601" mass="0" pos="0.026250000000000002 0 0" rgba="0.62 0.64000000000000001 0.68000000000000005 1"/>
            <site name="node2" class="/" pos="0 0 0"/>
            <body name="seg4" pos="0.052500000000000005 0 0">
              <joint name="hinge4" class="/" type="hinge" pos="0 0 0" axis="0 0 1" stiffness="0.55908411215692655" springref="0"/>
              <inertial pos="0.026249999999999992 0 0" mass="0.0051238403999999994" diaginertia="4.3784307638703868e-07 1.6146631864456794e-06 1.176944073691358e-06"/>
              <geom name="seg4" class="/" type="box" size="0.026249999999999996 0.0001905 0.01601" mass="0" pos="0.026249999999999996 0 0" rgba="0.62 0.64000000000000001 0.68000000000000005 1"/>
              <site name="node3" class="/" pos="0 0 0"/>
              <body name="seg5" pos="0.052499999999999991 0 0">
                <joint name="hinge5" class="/" type="hinge" pos="0 0 0" axis="0 0 1" stiffness="0.87640084690505526" springref="0"/>
                <inertial pos="0.024999999999999994 0 0" mass="0.0088514529600000023" diaginertia="5.5751000322397651e-07 2.4010819576480521e-06 1.8445334455759279e-06"/>
                <geom name="seg5" class="/" type="box" size="0.025000000000000008 0.0001905 0.01601" mass="0" pos="0.025000000000000008 0 0" rgba="0.62 0.64000000000000001 0.68000000000000005 1"/>
                <geom name="pzt1_seg5_top" class="/" type="box" size="0.025000000000000008 0.000127 0.010286999999999999" mass="0" pos="0.024999999999999994 0.00031749999999999997 0" rgba="0.94999999999999996 0.55000000000000004 0.10000000000000001 1"/>
                <geom name="pzt1_seg5_bottom" class="/" type="box" size="0.025000000000000008 0.000127 0.010286999999999999" mass="0" pos="0.024999999999999994 -0.00031749999999999997 0" rgba="0.94999999999999996 0.55000000000000004 0.10000000000000001 1"/>
                <site name="node4" class="/" pos="0 0 0"/>
                <site name="pzt1_start" class="/" pos="0 0 0" rgba="0.94999999999999996 0.55000000000000004 0.10000000000000001 1"/>
                <body name="seg6" pos="0.050000000000000017 0 0">
                  <joint name="hinge6" class="/" type="hinge" pos="0 0 0" axis="0 0 1" stiffness="0.88155648882002879" springref="0"/>
                  <inertial pos="0.026249999999999992 0 0" mass="0.0051238403999999994" diaginertia="4.3784307638703868e-07 1.6146631864456794e-06 1.176944073691358e-06"/>
                  <geom name="seg6" class="/" type="box" size="0.026249999999999996 0.0001905 0.01601" mass="0" pos="0.026249999999999996 0 0" rgba="0.62 0.64000000000000001 0.68000000000000005 1"/>
                  <site name="node5" class="/" pos="0 0 0"/>
                  <site name="pzt1_end" class="/" pos="0 0 0" rgba="0.94999999999999996 0.55000000000000004 0.10000000000000001 1"/>
                  <body name="seg7" pos="0.052499999999999991 0 0">
                    <joint name="hinge7" class="/" type="hinge" pos="0 0 0" axis="0 0 1" stiffness="0.55388926779759262" springref="0"/>
                    <inertial pos="0.026249999999999992 0 0" mass="0.0051238403999999994" diaginertia="4.3784307638703868e-07 1.6146631864456794e-06 1.176944073691358e-06"/>
                    <geom name="seg7" class="/" type="box" size="0.026249999999999996 0.0001905 0.01601" mass="0" pos="0.026249999999999996 0 0" rgba="0.62 0.64000000000000001 0.68000000000000005 1"/>
                    <site name="node6" class="/" pos="0 0 0"/>
                    <body name="seg8" pos="0.052499999999999991 0 0">
                      <joint name="hinge8" class="/" type="hinge" pos="0 0 0" axis="0 0 1" stiffness="0.52230570106059382" springref="0"/>
                      <inertial pos="0.026249999999999992 0 0" mass="0.0051238403999999994" diaginertia="4.3784307638703868e-07 1.6146631864456794e-06 1.176944073691358e-06"/>
                      <geom name="seg8" class="/" type="box" size="0.026249999999999996 0.0001905 0.01601" mass="0" pos="0.026249999999999996 0 0" rgba="0.62 0.64000000000000001 0.68000000000000005 1"/>
                      <site name="node7" class="/" pos="0 0 0"/>
                      <body name="seg9" pos="0.052499999999999991 0 0">
                        <joint name="hinge9" class="/" type="hinge" pos="0 0 0" axis="0 0 1" stiffness="0.54379707389401633" springref="0"/>
                        <inertial pos="0.026249999999999992 0 0" mass="0.0051238403999999994" diaginertia="4.3784307638703868e-07 1.6146631864456794e-06 1.176944073691358e-06"/>
                        <geom name="seg9" class="/" type="box" size="0.026249999999999996 0.0001905 0.01601" mass="0" pos="0.026249999999999996 0 0" rgba="0.62 0.64000000000000001 0.68000000000000005 1"/>
                        <site name="node8" class="/" pos="0 0 0"/>
                        <body name="seg10" pos="0.052499999999999991 0 0">
                          <joint name="hinge10" class="/" type="hinge" pos="0 0 0" axis="0 0 1" stiffness="0.91726915011919574" springref="0"/>
                          <inertial pos="0.025000000000000019 0 0" mass="0.0088514529600000075" diaginertia="5.5751000322397682e-07 2.4010819576480554e-06 1.8445334455759309e-06"/>
                          <geom name="seg10" class="/" type="box" size="0.025000000000000022 0.0001905 0.01601" mass="0" pos="0.025000000000000022 0 0" rgba="0.62 0.64000000000000001 0.68000000000000005 1"/>
                          <geom name="pzt2_seg10_top" class="/" type="box" size="0.025000000000000022 0.000127 0.010286999999999999" mass="0" pos="0.025000000000000022 0.00031749999999999997 0" rgba="0.94999999999999996 0.55000000000000004 0.10000000000000001 1"/>
                          <geom name="pzt2_seg10_bottom" class="/" type="box" size="0.025000000000000022 0.000127 0.010286999999999999" mass="0" pos="0.025000000000000022 -0.00031749999999999997 0" rgba="0.94999999999999996 0.55000000000000004 0.10000000000000001 1"/>
                          <site name="node9" class="/" pos="0 0 0"/>
                          <site name="pzt2_start" class="/" pos="0 0 0" rgba="0.94999999999999996 0.55000000000000004 0.10000000000000001 1"/>
                          <body name="seg11" pos="0.050000000000000044 0 0">
                            <joint name="hinge11" class="/" type="hinge" pos="0 0 0" axis="0 0 1" stiffness="0.91565883747403498" springref="0"/>
                            <inertial pos="0.026249999999999992 0 0" mass="0.0051238403999999994" diaginertia="4.3784307638703868e-07 1.6146631864456794e-06 1.176944073691358e-06"/>
                            <geom name="seg11" class="/" type="box" size="0.026249999999999996 0.0001905 0.01601" mass="0" pos="0.026249999999999996 0 0" rgba="0.62 0.64000000000000001 0.68000000000000005 1"/>
                            <site name="node10" class="/" pos="0 0 0"/>
                            <site name="pzt2_end" class="/" pos="0 0 0" rgba="0.94999999999999996 0.55000000000000004 0.10000000000000001 1"/>
                            <body name="seg12" pos="0.052499999999999991 0 0">
                              <joint name="hinge12" class="/" type="hinge" pos="0 0 0" axis="0 0 1" stiffness="0.54045796286854997" springref="0"/>
                              <inertial pos="0.026249999999999992 0 0" mass="0.0051238403999999994" diaginertia="4.3784307638703868e-07 1.6146631864456794e-06 1.176944073691358e-06"/>
                              <geom name="seg12" class="/" type="box" size="0.026249999999999996 0.0001905 0.01601" mass="0" pos="0.026249999999999996 0 0" rgba="0.62 0.64000000000000001 0.68000000000000005 1"/>
                              <site name="node11" class="/" pos="0 0 0"/>
                              <body name="seg13" pos="0.052499999999999991 0 0">
                                <joint name="hinge13" class="/" type="hinge" pos="0 0 0" axis="0 0 1" stiffness="0.521581803413386" springref="0"/>
                                <inertial pos="0.026249999999999992 0 0" mass="0.0051238403999999994" diaginertia="4.3784307638703868e-07 1.6146631864456794e-06 1.176944073691358e-06"/>
                                <geom name="seg13" class="/" type="box" size="0.026249999999999996 0.0001905 0.01601" mass="0" pos="0.026249999999999996 0 0" rgba="0.62 0.64000000000000001 0.68000000000000005 1"/>
                                <site name="node12" class="/" pos="0 0 0"/>
                                <body name="seg14" pos="0.052499999999999991 0 0">
                                  <joint name="hinge14" class="/" type="hinge" pos="0 0 0" axis="0 0 1" stiffness="0.55909826907654758" springref="0"/>
                                  <inertial pos="0.026249999999999992 0 0" mass="0.0051238403999999994" diaginertia="4.3784307638703868e-07 1.6146631864456794e-06 1.176944073691358e-06"/>
                                  <geom name="seg14" class="/" type="box" size="0.026249999999999996 0.0001905 0.01601" mass="0" pos="0.026249999999999996 0 0" rgba="0.62 0.64000000000000001 0.68000000000000005 1"/>
                                  <site name="node13" class="/" pos="0 0 0"/>
                                  <body name="seg15" pos="0.052499999999999991 0 0">
                                    <joint name="hinge15" class="/" type="hinge" pos="0 0 0" axis="0 0 1" stiffness="0.89327448513655627" springref="0"/>
                                    <inertial pos="0.025000000000000019 0 0" mass="0.0088514529600000075" diaginertia="5.5751000322397682e-07 2.4010819576480554e-06 1.8445334455759309e-06"/>
                                    <geom name="seg15" class="/" type="box" size="0.025000000000000022 0.0001905 0.01601" mass="0" pos="0.025000000000000022 0 0" rgba="0.62 0.64000000000000001 0.68000000000000005 1"/>
                                    <geom name="pzt3_seg15_top" class="/" type="box" size="0.025000000000000022 0.000127 0.010286999999999999" mass="0" pos="0.025000000000000022 0.00031749999999999997 0" rgba="0.94999999999999996 0.55000000000000004 0.10000000000000001 1"/>
                                    <geom name="pzt3_seg15_bottom" class="/" type="box" size="0.025000000000000022 0.000127 0.010286999999999999" mass="0" pos="0.025000000000000022 -0.00031749999999999997 0" rgba="0.94999999999999996 0.55000000000000004 0.10000000000000001 1"/>
                                    <site name="node14" class="/" pos="0 0 0"/>
                                    <site name="pzt3_start" class="/" pos="0 0 0" rgba="0.94999999999999996 0.55000000000000004 0.10000000000000001 1"/>
                                    <body name="seg16" pos="0.050000000000000044 0 0">
                                      <joint name="hinge16" class="/" type="hinge" pos="0 0 0" axis="0 0 1" stiffness="1.0186917229451322" springref="0"/>
                                      <inertial pos="0.02200000000000002 0 0" mass="0.004294266240000004" diaginertia="3.6695419735294705e-07 1.0597105374078104e-06 6.9286023338514061e-07"/>
                                      <geom name="seg16" class="/" type="box" size="0.02200000000000002 0.0001905 0.01601" mass="0" pos="0.02200000000000002 0 0" rgba="0.62 0.64000000000000001 0.68000000000000005 1"/>
                                      <site name="node15" class="/" pos="0 0 0"/>
                                      <site name="pzt3_end" class="/" pos="0 0 0" rgba="0.94999999999999996 0.55000000000000004 0.10000000000000001 1"/>
                                      <body name="seg17" pos="0.044000000000000039 0 0">
                                        <joint name="hinge17" class="/" type="hinge" pos="0 0 0" axis="0 0 1" stiffness="0.69255142339788034" springref="0"/>
                                        <inertial pos="0.02200000000000002 0 0" mass="0.0042942662399999935" diaginertia="3.6695419735294621e-07 1.0597105374078042e-06 6.9286023338513542e-07"/>
                                        <geom name="seg17" class="/" type="box" size="0.021999999999999964 0.0001905 0.01601" mass="0" pos="0.021999999999999964 0 0" rgba="0.62 0.64000000000000001 0.68000000000000005 1"/>
                                        <site name="node16" class="/" pos="0 0 0"/>
                                        <body name="seg18" pos="0.043999999999999928 0 0">
                                          <joint name="hinge18" class="/" type="hinge" pos="0 0 0" axis="0 0 1" stiffness="0.68708321924079696" springref="0"/>
                                          <inertial pos="0.02200000000000002 0 0" mass="0.004294266240000004" diaginertia="3.6695419735294705e-07 1.0597105374078104e-06 6.9286023338514061e-07"/>
                                          <geom name="seg18" class="/" type="box" size="0.02200000000000002 0.0001905 0.01601" mass="0" pos="0.02200000000000002 0 0" rgba="0.62 0.64000000000000001 0.68000000000000005 1"/>
                                          <site name="node17" class="/" pos="0 0 0"/>
                                          <body name="seg19" pos="0.044000000000000039 0 0">
                                            <joint name="hinge19" class="/" type="hinge" pos="0 0 0" axis="0 0 1" stiffness="0.66646654956944518" springref="0"/>
                                            <inertial pos="0.021999999999999909 0 0" mass="0.0042942662399999935" diaginertia="3.6695419735294621e-07 1.0597105374078042e-06 6.9286023338513542e-07"/>
                                            <geom name="seg19" class="/" type="box" size="0.021999999999999964 0.0001905 0.01601" mass="0" pos="0.021999999999999964 0 0" rgba="0.62 0.64000000000000001 0.68000000000000005 1"/>
                                            <site name="node18" class="/" pos="0 0 0"/>
                                            <body name="seg20" pos="0.043999999999999928 0 0">
                                              <joint name="hinge20" class="/" type="hinge" pos="0 0 0" axis="0 0 1" stiffness="0.64974812933775972" springref="0"/>
                                              <inertial pos="0.02200000000000002 0 0" mass="0.004294266240000004" diaginertia="3.6695419735294705e-07 1.0597105374078104e-06 6.9286023338514061e-07"/>
                                              <geom name="seg20" class="/" type="box" size="0.02200000000000002 0.0001905 0.01601" mass="0" pos="0.02200000000000002 0 0" rgba="0.62 0.64000000000000001 0.68000000000000005 1"/>
                                              <site name="node19" class="/" pos="0 0 0"/>
                                              <site name="node20" class="/" pos="0.044000000000000039 0 0"/>
                                              <site name="tip" class="/" pos="0.044000000000000039 0 0" rgba="0.90000000000000002 0.10000000000000001 0.10000000000000001 1"/>
                                            </body>
                                          </body>
                                        </body>
                                      </body>
                                    </body>
                                  </body>
                                </body>
                              </body>
                            </body>
                          </body>
                        </body>
                      </body>
                    </body>
                  </body>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>
  <tendon>
    <fixed name="pzt1" class="/">
      <joint joint="hinge5" coef="0.2226671755496826"/>
      <joint joint="hinge6" coef="0.22397706956381339"/>
    </fixed>
    <fixed name="pzt2" class="/">
      <joint joint="hinge10" coef="0.2330505859244332"/>
      <joint joint="hinge11" coef="0.23264145376793643"/>
    </fixed>
    <fixed name="pzt3" class="/">
      <joint joint="hinge15" coef="0.22695426105344152"/>
      <joint joint="hinge16" coef="0.2588190204346062"/>
    </fixed>
  </tendon>
  <actuator>
    <position name="hub" class="/" joint="hub" kp="79.641133999999994" kv="49.847327999999997"/>
    <general name="pzt1" class="/" ctrlrange="-200 200" ctrllimited="true" forcelimited="true" forcerange="-200 200" gear="7.3664126864999996e-05" tendon="pzt1" biastype="affine" gainprm="1" biasprm="0 0 0"/>
    <general name="pzt2" class="/" ctrlrange="-200 200" ctrllimited="true" forcelimited="true" forcerange="-200 200" gear="7.3664126864999996e-05" tendon="pzt2" biastype="affine" gainprm="1" biasprm="0 0 0"/>
    <general name="pzt3" class="/" ctrlrange="-200 200" ctrllimited="true" forcelimited="true" forcerange="-200 200" gear="7.3664126864999996e-05" tendon="pzt3" biastype="affine" gainprm="1" biasprm="0 0 0"/>
  </actuator>
  <sensor>
    <jointpos name="hub_angle" joint="hub"/>
    <jointvel name="hub_rate" joint="hub"/>
    <tendonvel name="pzt1_a" tendon="pzt1"/>
    <tendonpos name="pzt1_rot" tendon="pzt1"/>
    <framelinvel name="pzt1_start_vel" objtype="site" objname="pzt1_start" reftype="body" refname="hub"/>
    <framelinvel name="pzt1_end_vel" objtype="site" objname="pzt1_end" reftype="body" refname="hub"/>
    <tendonvel name="pzt2_a" tendon="pzt2"/>
    <tendonpos name="pzt2_rot" tendon="pzt2"/>
    <framelinvel name="pzt2_start_vel" objtype="site" objname="pzt2_start" reftype="body" refname="hub"/>
    <framelinvel name="pzt2_end_vel" objtype="site" objname="pzt2_end" reftype="body" refname="hub"/>
    <tendonvel name="pzt3_a" tendon="pzt3"/>
    <tendonpos name="pzt3_rot" tendon="pzt3"/>
    <framelinvel name="pzt3_start_vel" objtype="site" objname="pzt3_start" reftype="body" refname="hub"/>
    <framelinvel name="pzt3_end_vel" objtype="site" objname="pzt3_end" reftype="body" refname="hub"/>
    <framepos name="tip_pos" objtype="site" objname="tip" reftype="body" refname="hub"/>
    <framepos name="node0_pos" objtype="site" objname="node0" reftype="body" refname="hub"/>
    <framepos name="node1_pos" objtype="site" objname="node1" reftype="body" refname="hub"/>
    <framepos name="node2_pos" objtype="site" objname="node2" reftype="body" refname="hub"/>
    <framepos name="node3_pos" objtype="site" objname="node3" reftype="body" refname="hub"/>
    <framepos name="node4_pos" objtype="site" objname="node4" reftype="body" refname="hub"/>
    <framepos name="node5_pos" objtype="site" objname="node5" reftype="body" refname="hub"/>
    <framepos name="node6_pos" objtype="site" objname="node6" reftype="body" refname="hub"/>
    <framepos name="node7_pos" objtype="site" objname="node7" reftype="body" refname="hub"/>
    <framepos name="node8_pos" objtype="site" objname="node8" reftype="body" refname="hub"/>
    <framepos name="node9_pos" objtype="site" objname="node9" reftype="body" refname="hub"/>
    <framepos name="node10_pos" objtype="site" objname="node10" reftype="body" refname="hub"/>
    <framepos name="node11_pos" objtype="site" objname="node11" reftype="body" refname="hub"/>
    <framepos name="node12_pos" objtype="site" objname="node12" reftype="body" refname="hub"/>
    <framepos name="node13_pos" objtype="site" objname="node13" reftype="body" refname="hub"/>
    <framepos name="node14_pos" objtype="site" objname="node14" reftype="body" refname="hub"/>
    <framepos name="node15_pos" objtype="site" objname="node15" reftype="body" refname="hub"/>
    <framepos name="node16_pos" objtype="site" objname="node16" reftype="body" refname="hub"/>
    <framepos name="node17_pos" objtype="site" objname="node17" reftype="body" refname="hub"/>
    <framepos name="node18_pos" objtype="site" objname="node18" reftype="body" refname="hub"/>
    <framepos name="node19_pos" objtype="site" objname="node19" reftype="body" refname="hub"/>
    <framepos name="node20_pos" objtype="site" objname="node20" reftype="body" refname="hub"/>
  </sensor>
</mujoco>
