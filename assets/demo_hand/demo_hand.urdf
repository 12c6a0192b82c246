<?xml version="1.0"?>
<!-- dexsynth demo hand: two fingers and an opposing thumb made of primitives.
     Hand frame: the palm box is centred at the origin, fingers point along +z and curl towards +x
     (the palm side); the thumb points along +x and curls towards +z. Each finger's distal joint
     follows its middle joint through <mimic>. Written for dexsynth (MIT). -->
<robot name="dexsynth_demo_hand">
  <link name="palm">
    <inertial><origin xyz="0 0 0"/><mass value="0.3"/><inertia ixx="0.000192" ixy="0" ixz="0" iyy="0.000192" iyz="0" izz="0.000192"/></inertial>
    <visual>
      <origin xyz="0 0 0"/>
      <geometry><box size="0.03 0.09 0.10"/></geometry>
    </visual>
    <collision>
      <origin xyz="0 0 0"/>
      <geometry><box size="0.03 0.09 0.10"/></geometry>
    </collision>
  </link>
  <joint name="index_mcp" type="revolute">
    <parent link="palm"/>
    <child link="index_proximal"/>
    <origin xyz="0.005 0.022 0.05" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.2" upper="1.6" effort="10" velocity="3"/>
  </joint>
  <link name="index_proximal">
    <inertial><origin xyz="0 0 0"/><mass value="0.03"/><inertia ixx="1.2e-06" ixy="0" ixz="0" iyy="1.2e-06" iyz="0" izz="1.2e-06"/></inertial>
    <visual>
      <origin xyz="0 0 0.0225" rpy="0 0 0"/>
      <geometry><cylinder radius="0.009" length="0.045"/></geometry>
    </visual>
    <collision>
      <origin xyz="0 0 0.0225" rpy="0 0 0"/>
      <geometry><cylinder radius="0.009" length="0.045"/></geometry>
    </collision>
  </link>
  <joint name="index_pip" type="revolute">
    <parent link="index_proximal"/>
    <child link="index_middle"/>
    <origin xyz="0 0 0.045" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="0.0" upper="1.6" effort="10" velocity="3"/>
  </joint>
  <link name="index_middle">
    <inertial><origin xyz="0 0 0"/><mass value="0.03"/><inertia ixx="1.2e-06" ixy="0" ixz="0" iyy="1.2e-06" iyz="0" izz="1.2e-06"/></inertial>
    <visual>
      <origin xyz="0 0 0.0175" rpy="0 0 0"/>
      <geometry><cylinder radius="0.009" length="0.035"/></geometry>
    </visual>
    <collision>
      <origin xyz="0 0 0.0175" rpy="0 0 0"/>
      <geometry><cylinder radius="0.009" length="0.035"/></geometry>
    </collision>
  </link>
  <joint name="index_dip" type="revolute">
    <parent link="index_middle"/>
    <child link="index_distal"/>
    <origin xyz="0 0 0.035" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="0.0" upper="1.3" effort="10" velocity="3"/>
    <mimic joint="index_pip" multiplier="0.8" offset="0"/>
  </joint>
  <link name="index_distal">
    <inertial><origin xyz="0 0 0"/><mass value="0.03"/><inertia ixx="1.2e-06" ixy="0" ixz="0" iyy="1.2e-06" iyz="0" izz="1.2e-06"/></inertial>
    <visual>
      <origin xyz="0 0 0.011" rpy="0 0 0"/>
      <geometry><cylinder radius="0.009" length="0.022"/></geometry>
    </visual>
    <collision>
      <origin xyz="0 0 0.011" rpy="0 0 0"/>
      <geometry><cylinder radius="0.009" length="0.022"/></geometry>
    </collision>
    <visual>
      <origin xyz="0 0 0.022"/>
      <geometry><sphere radius="0.009"/></geometry>
    </visual>
    <collision>
      <origin xyz="0 0 0.022"/>
      <geometry><sphere radius="0.009"/></geometry>
    </collision>
  </link>
  <joint name="middle_mcp" type="revolute">
    <parent link="palm"/>
    <child link="middle_proximal"/>
    <origin xyz="0.005 -0.022 0.05" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.2" upper="1.6" effort="10" velocity="3"/>
  </joint>
  <link name="middle_proximal">
    <inertial><origin xyz="0 0 0"/><mass value="0.03"/><inertia ixx="1.2e-06" ixy="0" ixz="0" iyy="1.2e-06" iyz="0" izz="1.2e-06"/></inertial>
    <visual>
      <origin xyz="0 0 0.0225" rpy="0 0 0"/>
      <geometry><cylinder radius="0.009" length="0.045"/></geometry>
    </visual>
    <collision>
      <origin xyz="0 0 0.0225" rpy="0 0 0"/>
      <geometry><cylinder radius="0.009" length="0.045"/></geometry>
    </collision>
  </link>
  <joint name="middle_pip" type="revolute">
    <parent link="middle_proximal"/>
    <child link="middle_middle"/>
    <origin xyz="0 0 0.045" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="0.0" upper="1.6" effort="10" velocity="3"/>
  </joint>
  <link name="middle_middle">
    <inertial><origin xyz="0 0 0"/><mass value="0.03"/><inertia ixx="1.2e-06" ixy="0" ixz="0" iyy="1.2e-06" iyz="0" izz="1.2e-06"/></inertial>
    <visual>
      <origin xyz="0 0 0.0175" rpy="0 0 0"/>
      <geometry><cylinder radius="0.009" length="0.035"/></geometry>
    </visual>
    <collision>
      <origin xyz="0 0 0.0175" rpy="0 0 0"/>
      <geometry><cylinder radius="0.009" length="0.035"/></geometry>
    </collision>
  </link>
  <joint name="middle_dip" type="revolute">
    <parent link="middle_middle"/>
    <child link="middle_distal"/>
    <origin xyz="0 0 0.035" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="0.0" upper="1.3" effort="10" velocity="3"/>
    <mimic joint="middle_pip" multiplier="0.8" offset="0"/>
  </joint>
  <link name="middle_distal">
    <inertial><origin xyz="0 0 0"/><mass value="0.03"/><inertia ixx="1.2e-06" ixy="0" ixz="0" iyy="1.2e-06" iyz="0" izz="1.2e-06"/></inertial>
    <visual>
      <origin xyz="0 0 0.011" rpy="0 0 0"/>
      <geometry><cylinder radius="0.009" length="0.022"/></geometry>
    </visual>
    <collision>
      <origin xyz="0 0 0.011" rpy="0 0 0"/>
      <geometry><cylinder radius="0.009" length="0.022"/></geometry>
    </collision>
    <visual>
      <origin xyz="0 0 0.022"/>
      <geometry><sphere radius="0.009"/></geometry>
    </visual>
    <collision>
      <origin xyz="0 0 0.022"/>
      <geometry><sphere radius="0.009"/></geometry>
    </collision>
  </link>
  <joint name="thumb_rotation" type="revolute">
    <parent link="palm"/>
    <child link="thumb_base"/>
    <origin xyz="0.015 0 -0.035" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.6" upper="0.6" effort="10" velocity="3"/>
  </joint>
  <link name="thumb_base">
    <inertial><origin xyz="0 0 0"/><mass value="0.02"/><inertia ixx="8e-07" ixy="0" ixz="0" iyy="8e-07" iyz="0" izz="8e-07"/></inertial>
    <collision>
      <origin xyz="0.006 0 0"/>
      <geometry><sphere radius="0.011"/></geometry>
    </collision>
  </link>
  <joint name="thumb_mcp" type="revolute">
    <parent link="thumb_base"/>
    <child link="thumb_proximal"/>
    <origin xyz="0.01 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-0.3" upper="1.4" effort="10" velocity="3"/>
  </joint>
  <link name="thumb_proximal">
    <inertial><origin xyz="0 0 0"/><mass value="0.03"/><inertia ixx="1.2e-06" ixy="0" ixz="0" iyy="1.2e-06" iyz="0" izz="1.2e-06"/></inertial>
    <visual>
      <origin xyz="0.02 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.01" length="0.04"/></geometry>
    </visual>
    <collision>
      <origin xyz="0.02 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.01" length="0.04"/></geometry>
    </collision>
  </link>
  <joint name="thumb_ip" type="revolute">
    <parent link="thumb_proximal"/>
    <child link="thumb_distal"/>
    <origin xyz="0.04 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="0.0" upper="1.4" effort="10" velocity="3"/>
  </joint>
  <link name="thumb_distal">
    <inertial><origin xyz="0 0 0"/><mass value="0.03"/><inertia ixx="1.2e-06" ixy="0" ixz="0" iyy="1.2e-06" iyz="0" izz="1.2e-06"/></inertial>
    <visual>
      <origin xyz="0.014 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.01" length="0.028"/></geometry>
    </visual>
    <collision>
      <origin xyz="0.014 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.01" length="0.028"/></geometry>
    </collision>
    <visual>
      <origin xyz="0.028 0 0"/>
      <geometry><sphere radius="0.01"/></geometry>
    </visual>
    <collision>
      <origin xyz="0.028 0 0"/>
      <geometry><sphere radius="0.01"/></geometry>
    </collision>
  </link>
</robot>
