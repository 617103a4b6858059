<?xml version='1.0' encoding='utf-8'?>
<robot name="powercube">
  <link name="base_link">
    <inertial>
      <origin xyz="0.0 0.0 -0.065" rpy="0.0 -0.0 0.0"/>
      <mass value="2.6136000000000004"/>
      <inertia ixx="0.010628640000000002" ixy="0.0" ixz="0.0" iyy="0.010628640000000002" iyz="0.0" izz="0.02108304"/>
    </inertial>
    <visual name="base">
      <geometry>
        <box size="0.22 0.22 0.02"/>
      </geometry>
      <origin xyz="0.0 0.0 -0.065" rpy="0.0 -0.0 0.0"/>
      <material name="base">
        <color rgba="0.75 0.75 0.78 1.0"/>
      </material>
    </visual>
    <collision name="base">
      <geometry>
        <box size="0.22 0.22 0.02"/>
      </geometry>
      <origin xyz="0.0 0.0 -0.065" rpy="0.0 -0.0 0.0"/>
    </collision>
  </link>
  <link name="link1">
    <inertial>
      <origin xyz="0.0 0.0 0.04196963171993535" rpy="0.0 -0.0 0.0"/>
      <mass value="2.5864609410546886"/>
      <inertia ixx="0.026395334981497192" ixy="0.0" ixz="0.0" iyy="0.026395334981497192" iyz="0.0" izz="0.004612991155878888"/>
    </inertial>
    <visual name="module1">
      <geometry>
        <box size="0.11 0.11 0.11"/>
      </geometry>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0"/>
      <material name="module1">
        <color rgba="0.25 0.32 0.45 1.0"/>
      </material>
    </visual>
    <visual name="tube1">
      <geometry>
        <cylinder radius="0.033" length="0.368"/>
      </geometry>
      <origin xyz="0.0 0.0 0.184" rpy="0.0 -0.0 0.0"/>
      <material name="tube1">
        <color rgba="0.75 0.75 0.78 1.0"/>
      </material>
    </visual>
    <collision name="module1">
      <geometry>
        <box size="0.11 0.11 0.11"/>
      </geometry>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0"/>
    </collision>
    <collision name="tube1">
      <geometry>
        <cylinder radius="0.033" length="0.368"/>
      </geometry>
      <origin xyz="0.0 0.0 0.184" rpy="0.0 -0.0 0.0"/>
    </collision>
  </link>
  <link name="link2">
    <inertial>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0"/>
      <mass value="1.6550555555555557"/>
      <inertia ixx="0.0029453859053497947" ixy="0.0" ixz="0.0" iyy="0.0029453859053497947" iyz="0.0" izz="0.0029453859053497947"/>
    </inertial>
    <visual name="module2">
      <geometry>
        <box size="0.10333333333333333 0.10333333333333333 0.10333333333333333"/>
      </geometry>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0"/>
      <material name="module2">
        <color rgba="0.25 0.32 0.45 1.0"/>
      </material>
    </visual>
    <collision name="module2">
      <geometry>
        <box size="0.10333333333333333 0.10333333333333333 0.10333333333333333"/>
      </geometry>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0"/>
    </collision>
  </link>
  <link name="link3">
    <inertial>
      <origin xyz="0.0 0.0 0.05392018508433564" rpy="0.0 -0.0 0.0"/>
      <mass value="1.8888840340614212"/>
      <inertia ixx="0.02272457117404705" ixy="0.0" ixz="0.0" iyy="0.02272457117404705" iyz="0.0" izz="0.0025151936931277685"/>
    </inertial>
    <visual name="module3">
      <geometry>
        <box size="0.09666666666666666 0.09666666666666666 0.09666666666666666"/>
      </geometry>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0"/>
      <material name="module3">
        <color rgba="0.25 0.32 0.45 1.0"/>
      </material>
    </visual>
    <visual name="tube3">
      <geometry>
        <cylinder radius="0.028999999999999998" length="0.3815"/>
      </geometry>
      <origin xyz="0.0 0.0 0.19075" rpy="0.0 -0.0 0.0"/>
      <material name="tube3">
        <color rgba="0.75 0.75 0.78 1.0"/>
      </material>
    </visual>
    <collision name="module3">
      <geometry>
        <box size="0.09666666666666666 0.09666666666666666 0.09666666666666666"/>
      </geometry>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0"/>
    </collision>
    <collision name="tube3">
      <geometry>
        <cylinder radius="0.028999999999999998" length="0.3815"/>
      </geometry>
      <origin xyz="0.0 0.0 0.19075" rpy="0.0 -0.0 0.0"/>
    </collision>
  </link>
  <link name="link4">
    <inertial>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0"/>
      <mass value="1.0935"/>
      <inertia ixx="0.0014762249999999996" ixy="0.0" ixz="0.0" iyy="0.0014762249999999996" iyz="0.0" izz="0.0014762249999999996"/>
    </inertial>
    <visual name="module4">
      <geometry>
        <box size="0.09 0.09 0.09"/>
      </geometry>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0"/>
      <material name="module4">
        <color rgba="0.25 0.32 0.45 1.0"/>
      </material>
    </visual>
    <collision name="module4">
      <geometry>
        <box size="0.09 0.09 0.09"/>
      </geometry>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0"/>
    </collision>
  </link>
  <link name="link5">
    <inertial>
      <origin xyz="0.0 0.0 0.046008211908655394" rpy="0.0 -0.0 0.0"/>
      <mass value="1.23702288926943"/>
      <inertia ixx="0.010193665482871418" ixy="0.0" ixz="0.0" iyy="0.010193665482871418" iyz="0.0" izz="0.001209286316585496"/>
    </inertial>
    <visual name="module5">
      <geometry>
        <box size="0.08333333333333334 0.08333333333333334 0.08333333333333334"/>
      </geometry>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0"/>
      <material name="module5">
        <color rgba="0.25 0.32 0.45 1.0"/>
      </material>
    </visual>
    <visual name="tube5">
      <geometry>
        <cylinder radius="0.025" length="0.3085"/>
      </geometry>
      <origin xyz="0.0 0.0 0.15425" rpy="0.0 -0.0 0.0"/>
      <material name="tube5">
        <color rgba="0.75 0.75 0.78 1.0"/>
      </material>
    </visual>
    <collision name="module5">
      <geometry>
        <box size="0.08333333333333334 0.08333333333333334 0.08333333333333334"/>
      </geometry>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0"/>
    </collision>
    <collision name="tube5">
      <geometry>
        <cylinder radius="0.025" length="0.3085"/>
      </geometry>
      <origin xyz="0.0 0.0 0.15425" rpy="0.0 -0.0 0.0"/>
    </collision>
  </link>
  <link name="link6">
    <inertial>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0"/>
      <mass value="0.6759444444444443"/>
      <inertia ixx="0.0006621752057613166" ixy="0.0" ixz="0.0" iyy="0.0006621752057613166" iyz="0.0" izz="0.0006621752057613166"/>
    </inertial>
    <visual name="module6">
      <geometry>
        <box size="0.07666666666666666 0.07666666666666666 0.07666666666666666"/>
      </geometry>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0"/>
      <material name="module6">
        <color rgba="0.25 0.32 0.45 1.0"/>
      </material>
    </visual>
    <collision name="module6">
      <geometry>
        <box size="0.07666666666666666 0.07666666666666666 0.07666666666666666"/>
      </geometry>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0"/>
    </collision>
  </link>
  <link name="link7">
    <inertial>
      <origin xyz="0.0 0.0 0.044987957015369305" rpy="0.0 -0.0 0.0"/>
      <mass value="0.7780891740778506"/>
      <inertia ixx="0.005093954418648079" ixy="0.0" ixz="0.0" iyy="0.005093954418648079" iyz="0.0" izz="0.0005209978590847781"/>
    </inertial>
    <visual name="module7">
      <geometry>
        <box size="0.07 0.07 0.07"/>
      </geometry>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0"/>
      <material name="module7">
        <color rgba="0.25 0.32 0.45 1.0"/>
      </material>
    </visual>
    <visual name="tube7">
      <geometry>
        <cylinder radius="0.021" length="0.2656"/>
      </geometry>
      <origin xyz="0.0 0.0 0.1328" rpy="0.0 -0.0 0.0"/>
      <material name="tube7">
        <color rgba="0.75 0.75 0.78 1.0"/>
      </material>
    </visual>
    <collision name="module7">
      <geometry>
        <box size="0.07 0.07 0.07"/>
      </geometry>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0"/>
    </collision>
    <collision name="tube7">
      <geometry>
        <cylinder radius="0.021" length="0.2656"/>
      </geometry>
      <origin xyz="0.0 0.0 0.1328" rpy="0.0 -0.0 0.0"/>
    </collision>
  </link>
  <link name="tip"/>
  <joint name="joint1" type="revolute">
    <parent link="base_link"/>
    <child link="link1"/>
    <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0"/>
    <axis xyz="0.0 0.0 1.0"/>
    <limit effort="0.0" velocity="2.618" lower="-2.792526803190927" upper="2.792526803190927"/>
  </joint>
  <joint name="joint2" type="revolute">
    <parent link="link1"/>
    <child link="link2"/>
    <origin xyz="0.0 0.0 0.368" rpy="-1.5707963267948966 -0.0 0.0"/>
    <axis xyz="0.0 0.0 1.0"/>
    <limit effort="0.0" velocity="2.618" lower="-1.6580627893946132" upper="1.6580627893946132"/>
  </joint>
  <joint name="joint3" type="revolute">
    <parent link="link2"/>
    <child link="link3"/>
    <origin xyz="0.0 0.0 0.0" rpy="1.5707963267948966 -0.0 0.0"/>
    <axis xyz="0.0 0.0 1.0"/>
    <limit effort="0.0" velocity="2.618" lower="-2.792526803190927" upper="2.792526803190927"/>
  </joint>
  <joint name="joint4" type="revolute">
    <parent link="link3"/>
    <child link="link4"/>
    <origin xyz="0.0 0.0 0.3815" rpy="-1.5707963267948966 -0.0 0.0"/>
    <axis xyz="0.0 0.0 1.0"/>
    <limit effort="0.0" velocity="2.618" lower="-1.5707963267948966" upper="1.5707963267948966"/>
  </joint>
  <joint name="joint5" type="revolute">
    <parent link="link4"/>
    <child link="link5"/>
    <origin xyz="0.0 0.0 0.0" rpy="1.5707963267948966 -0.0 0.0"/>
    <axis xyz="0.0 0.0 1.0"/>
    <limit effort="0.0" velocity="2.618" lower="-2.792526803190927" upper="2.792526803190927"/>
  </joint>
  <joint name="joint6" type="revolute">
    <parent link="link5"/>
    <child link="link6"/>
    <origin xyz="0.0 0.0 0.3085" rpy="-1.5707963267948966 -0.0 0.0"/>
    <axis xyz="0.0 0.0 1.0"/>
    <limit effort="0.0" velocity="4.189" lower="-2.0943951023931953" upper="2.0943951023931953"/>
  </joint>
  <joint name="joint7" type="revolute">
    <parent link="link6"/>
    <child link="link7"/>
    <origin xyz="0.0 0.0 0.0" rpy="1.5707963267948966 -0.0 0.0"/>
    <axis xyz="0.0 0.0 1.0"/>
    <limit effort="0.0" velocity="6.283" lower="-12.566370614359172" upper="12.566370614359172"/>
  </joint>
  <joint name="tip_joint" type="fixed">
    <parent link="link7"/>
    <child link="tip"/>
    <origin xyz="0.0 0.0 0.2656" rpy="0.0 -0.0 0.0"/>
  </joint>
</robot>
