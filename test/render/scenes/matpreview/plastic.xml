<!-- matpreview's preview object: smooth plastic with a checkerboard base, nonlinear. -->
<bsdf type="plastic">
    <texture type="checkerboard" name="diffuse_reflectance">
        <rgb name="color0" value="0.8, 0.1, 0.1"/>
        <rgb name="color1" value="0.1, 0.1, 0.8"/>
        <transform name="to_uv">
            <scale x="6" y="6"/>
        </transform>
    </texture>
    <float name="int_ior" value="1.5"/>
    <boolean name="nonlinear" value="true"/>
</bsdf>
