"""The rig application (the ROS convention's bringup package): the launch file and the graph parameter files, the graph runner and its report, campaigns, their report and export."""
