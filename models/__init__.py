"""MJCF airframes (installed as ``hut_mj.models``): mav.xml, uav_z.xml, uav_zd.xml."""
