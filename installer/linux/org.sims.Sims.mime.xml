<?xml version="1.0" encoding="UTF-8"?>
<mime-info xmlns="http://www.freedesktop.org/standards/shared-mime-info">
  <mime-type type="application/x-sims-walk-log">
    <comment>SIMS walk log</comment>
    <sub-class-of type="application/octet-stream"/>
    <generic-icon name="org.sims.Sims"/>
    <glob pattern="*.dat"/>
    <!-- 66-byte records, each ending in the bytes AB AB: the first at offsets 64-65 -->
    <magic priority="60">
      <match type="big16" value="0xabab" offset="64">
        <match type="big16" value="0xabab" offset="130"/>
      </match>
    </magic>
  </mime-type>
  <mime-type type="application/x-sims-session">
    <comment>SIMS session</comment>
    <sub-class-of type="application/json"/>
    <generic-icon name="org.sims.Sims"/>
    <glob pattern="*.sims.json" weight="60"/>
  </mime-type>
</mime-info>
