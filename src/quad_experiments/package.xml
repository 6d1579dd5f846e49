<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>quad_experiments</name>
  <version>0.1.0</version>
  <description>Experiments and the demo report: seed study, floor, calibration, robustness.</description>
  <maintainer email="maintainers@quad-attitude-control.invalid">quad attitude control maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>ament_index_python</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend>quad_attitude_control</exec_depend>
  <exec_depend>quad_plant_sim</exec_depend>
  <exec_depend>quad_scenarios</exec_depend>
  <exec_depend>quad_serial_bridge</exec_depend>
  <exec_depend>quad_tuning</exec_depend>
  <exec_depend>quad_logging</exec_depend>
  <!-- pip (requirements.txt): numba -->

  <test_depend>ament_flake8</test_depend>
  <test_depend>ament_pep257</test_depend>
  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
