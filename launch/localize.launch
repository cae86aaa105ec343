<!-- The localizer alone, for any robot that already publishes a scan, odometry and the tf
     base_link -> laser (and odom -> base_link when ~odom_source is tf). By default it starts a
     nodelet manager and loads the racecar_mcl/Localizer nodelet into it; car.launch loads it into
     the car's manager instead (start_manager:=false manager:=...).
     The node is named particle_filter, like the MIT particle filter, so tools written for that
     one find it. -->
<launch>
  <arg name="map" default="$(find racecar_mcl)/maps/basement.yaml"
       doc="map_server yaml of the map to localize in" />
  <arg name="params" default="$(find racecar_mcl)/cfg/sim.yaml"
       doc="rosparam yaml loaded into the localizer's private namespace (cfg/sim.yaml, cfg/car.yaml)" />
  <arg name="map_source" default="file"
       doc="file (load `map`) or topic (a latched nav_msgs/OccupancyGrid on /map, e.g. map_server)" />
  <arg name="overrides" default=""
       doc="another rosparam yaml loaded after `params` (its values win); empty: none" />
  <arg name="scan_topic" default="/scan" doc="sensor_msgs/LaserScan in" />
  <arg name="odom_topic" default="/odom" doc="nav_msgs/Odometry in (used when ~odom_source is topic)" />
  <arg name="particles" default="4000" doc="number of particles (overrides the params file)" />
  <arg name="tf_mode" default="map_to_odom"
       doc="map_to_odom (publish map -> odom) or map_to_base (map -> base_link, no odom frame)" />
  <arg name="manager" default="mcl_manager" doc="name of the nodelet manager to load into" />
  <arg name="start_manager" default="true"
       doc="start the manager here; false to load into one started elsewhere" />
  <arg name="standalone" default="false"
       doc="run the localizer_node executable instead of the nodelet (no manager)" />
  <arg name="rviz" default="false" doc="open RViz with rviz/mcl.rviz" />
  <arg name="output" default="screen" doc="screen or log" />

  <!-- The two variants differ only in what is started; parameters and remappings are shared. -->
  <arg if="$(arg standalone)" name="node_pkg" value="racecar_mcl" />
  <arg if="$(arg standalone)" name="node_type" value="localizer_node" />
  <arg if="$(arg standalone)" name="node_args" value="" />
  <arg unless="$(arg standalone)" name="node_pkg" value="nodelet" />
  <arg unless="$(arg standalone)" name="node_type" value="nodelet" />
  <arg unless="$(arg standalone)" name="node_args" value="load racecar_mcl/Localizer $(arg manager)" />

  <group unless="$(arg standalone)">
    <node if="$(arg start_manager)" pkg="nodelet" type="nodelet" name="$(arg manager)"
          args="manager" output="$(arg output)" />
  </group>

  <node pkg="$(arg node_pkg)" type="$(arg node_type)" name="particle_filter"
        args="$(arg node_args)" output="$(arg output)">
    <rosparam command="load" file="$(arg params)" />
    <rosparam if="$(eval arg('overrides') != '')" command="load" file="$(arg overrides)" />
    <!-- After the params files, so these win. -->
    <param name="map_source" value="$(arg map_source)" />
    <param name="map_file" value="$(arg map)" />
    <param name="particles" value="$(arg particles)" />
    <param name="tf_mode" value="$(arg tf_mode)" />
    <remap from="scan" to="$(arg scan_topic)" />
    <remap from="odom" to="$(arg odom_topic)" />
  </node>

  <node if="$(arg rviz)" pkg="rviz" type="rviz" name="rviz"
        args="-d $(find racecar_mcl)/rviz/mcl.rviz" output="$(arg output)" />
</launch>
