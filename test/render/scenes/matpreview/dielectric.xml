<!-- matpreview's preview object: smooth BK7 glass over the diffuse interior. -->
<bsdf type="dielectric">
    <string name="int_ior" value="bk7"/>
    <string name="ext_ior" value="air"/>
</bsdf>
