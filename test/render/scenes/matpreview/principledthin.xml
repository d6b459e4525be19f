<!-- matpreview's preview object: thin principled with diffuse and specular transmission. -->
<bsdf type="principledthin">
    <rgb name="base_color" value="0.3, 0.7, 0.4"/>
    <float name="roughness" value="0.4"/>
    <float name="spec_trans" value="0.4"/>
    <float name="diff_trans" value="0.5"/>
    <float name="eta" value="1.4"/>
</bsdf>
