<?xml version="1.0" encoding="UTF-8"?>
<component type="desktop-application">
  <id>org.sims.Sims</id>
  <metadata_license>CC0-1.0</metadata_license>
  <project_license>MIT</project_license>
  <name>SIMS</name>
  <summary>Map where indoor photos were taken from a sensor rig's walk log</summary>
  <developer id="org.sims">
    <name>The SIMS developers</name>
  </developer>
  <description>
    <p>
      SIMS (Spatial Image Management System) turns a walk recorded by a wearable sensor rig
      into a map of where indoor photos were taken. It counts the steps, estimates the heading
      of every step, matches the photos to the rig's snapshots and shows the route with a
      marker and field of view for every photo.
    </p>
    <ul>
      <li>Open a walk log from the rig's USB drive, or stream a walk live from the rig</li>
      <li>Review, tune and compare the heading methods</li>
      <li>Write the position and direction of every photo into its metadata</li>
      <li>Export a report of the walk</li>
    </ul>
  </description>
  <launchable type="desktop-id">org.sims.Sims.desktop</launchable>
  <provides>
    <binary>sims</binary>
    <mediatype>application/x-sims-walk-log</mediatype>
    <mediatype>application/x-sims-session</mediatype>
  </provides>
  <categories>
    <category>Graphics</category>
    <category>Viewer</category>
  </categories>
  <content_rating type="oars-1.1"/>
  <releases>
    <release version="0.1.0" date="2026-12-16"/>
  </releases>
</component>
